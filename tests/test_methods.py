"""Methods in one shape: the cross-validated choice among candidates, and the bars every run
adds (the best fixed list, the oracle over everything, the library oracle)."""

import numpy as np

from toolbox import pipeline
from toolbox.methods import build_method
from toolbox.scenario import load_scenario
from tests.test_pipeline import write

CV = ("  - kind: cross_validated\n    name: cv\n    folds: 4\n    candidates:\n"
      "      - {kind: conseqopt_regressor, name: ridge}\n"
      "      - {kind: conseqopt_regressor, name: trees, estimator: {kind: extra_trees, n_estimators: 20}}\n"
      "      - {kind: static_greedy, name: fixed}\n")


def test_cross_validation_picks_the_best_candidate_and_predicts_as_it(tmp_path):
    path = write(tmp_path, train=60, test=20)
    path.write_text(path.read_text().replace("methods:\n", "methods:\n" + CV))
    scenario = load_scenario(path)
    results = pipeline.run(scenario, tmp_path / "out", workers=1)
    selection = results["methods"]["cv"]["selection"]
    means = {name: c["mean_value"] for name, c in selection["candidates"].items()}
    assert set(means) == {"ridge", "trees", "fixed"} and selection["folds"] == 4
    assert all(len(c["per_fold"]) == 4 for c in selection["candidates"].values())
    assert selection["chosen"] == max(means, key=means.get)
    # the chosen candidate refitted alone on the whole training split gives the same lists
    from toolbox.evaluation import build_domain, collect, evaluation_key
    from toolbox.parallel import InProcessExecutor
    from toolbox.store import Store

    domain = build_domain(scenario)
    with Store(tmp_path / "out" / "store.sqlite") as store:
        data, _ = collect(scenario, domain, store, evaluation_key(scenario, domain), InProcessExecutor())
    spec = next(c for c in scenario.methods[0].candidates if c.display_name == selection["chosen"])
    alone = build_method(spec, 0, scenario, data["train"]).fit(data["train"])
    np.testing.assert_array_equal(alone.predict(data["test"]), results["methods"]["cv"]["test_lists"])


def test_every_run_has_the_fixed_list_and_both_oracles(tmp_path):
    path = write(tmp_path, train=30, test=10)
    text = path.read_text().replace("  - {kind: static_greedy}\n", "")
    path.write_text(text)
    results = pipeline.run(load_scenario(path), tmp_path / "out", workers=1)
    roles = {name: (m["kind"], m["role"]) for name, m in results["methods"].items()}
    assert roles["static greedy"] == ("static_greedy", "baseline")
    assert roles["oracle"] == ("oracle", "oracle") and roles["oracle (library only)"] == ("oracle", "oracle")
    lists = np.asarray(results["methods"]["oracle (library only)"]["test_lists"])
    assert lists.max() < results["sizes"]["n_actions"]
    everything = results["methods"]["oracle"]["slots"]["value"]["mean"]
    library = results["methods"]["oracle (library only)"]["slots"]["value"]["mean"]
    assert all(e >= l - 1e-12 for e, l in zip(everything, library))
    assert results["methods"]["oracle"]["slots"]["regret"]["mean"] == [0.0, 0.0, 0.0]
    assert set(results["versus_fixed_list"]["methods"]) == set(results["methods"]) - {"static greedy"}
    headroom = results["context_headroom"]
    assert {"best fixed list", "per-environment oracle"} <= set(headroom)
    fixed = headroom["best fixed list"]["value"]["mean"]
    assert fixed == results["methods"]["static greedy"]["slots"]["value"]["mean"]


def test_an_auto_estimator_chooses_itself_in_a_run_and_scp_refuses_it(tmp_path):
    import pytest

    from toolbox.scenario import ScenarioError

    path = write(tmp_path, train=60, test=20)
    auto = ("  - {kind: conseqopt_regressor, name: auto-r, estimator: {kind: auto}}\n"
            "  - {kind: conseqopt_classifier, name: auto-c, estimator: {kind: auto}}\n")
    path.write_text(path.read_text().replace("methods:\n", "methods:\n" + auto))
    scenario = load_scenario(path)
    results = pipeline.run(scenario, tmp_path / "out", workers=1)
    for name in ("auto-r", "auto-c"):
        lists = np.asarray(results["methods"][name]["test_lists"])
        assert lists.shape == (20, scenario.slots)
    bad = tmp_path / "bad.yaml"
    bad.write_text(path.read_text().replace(
        "  - {kind: conseqopt_classifier, name: auto-c, estimator: {kind: auto}}\n",
        "  - {kind: scp, name: auto-s, estimator: {kind: auto}}\n"))
    with pytest.raises(ScenarioError, match=r"estimator"):
        load_scenario(bad)
