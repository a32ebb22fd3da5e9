"""The saved model of a run and the planning API: same lists in a fresh process, one clear
error for every bad bundle, budget and method."""

import fractions
import json
import shutil
import subprocess
import sys

import pytest

import toolbox
from toolbox import pipeline
from toolbox.scenario import load_scenario
from tests.test_pipeline import write

FRESH_PROCESS = """
import json, sys
import toolbox
lists = {}
for method in json.loads(sys.argv[2]):
    planner = toolbox.load(sys.argv[1], method=method)
    lists[method] = [planner.select(planner.environment("test", i), budget=3) for i in range(int(sys.argv[3]))]
print(json.dumps(lists))
"""
METHODS = ["ConSeqOpt", "classifier", "SCP", "static_greedy"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("model")
    results = pipeline.run(load_scenario(write(tmp)), tmp / "out", workers=1)
    return results, tmp / "out" / "model"


def test_bundle_lists_every_fitted_learner_and_baseline(run):
    results, model = run
    manifest = json.loads((model / "manifest.json").read_text())
    assert [m["name"] for m in manifest["methods"]] == results["model"]["methods"]
    assert set(results["model"]["methods"]) == {
        name for name, m in results["methods"].items() if m["role"] in ("learned", "baseline")}
    assert manifest["action_ids"] == results["action_ids"][: results["sizes"]["n_actions"]]
    assert manifest["versions"]["toolbox"] == toolbox.__version__


def test_a_fresh_process_gets_exactly_the_lists_of_the_run(run):
    results, model = run
    out = subprocess.run([sys.executable, "-c", FRESH_PROCESS, str(model), json.dumps(METHODS),
                          str(results["sizes"]["test"])], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    ids = results["action_ids"]
    for method in METHODS:
        expected = [[ids[j] for j in row] for row in results["methods"][method]["test_lists"]]
        assert json.loads(out.stdout)[method] == expected, method


def test_plan_tries_the_list_in_order_until_a_success(run):
    results, model = run
    planner = toolbox.load(model, "ConSeqOpt")
    for i in range(5):
        result = planner.plan(planner.environment("test", i), budget=3)
        assert result.actions == planner.select(planner.environment("test", i), budget=3)
        assert result.tried == result.actions[: len(result.tried)]
        assert result.success == (result.action is not None)
        if result.success:
            assert result.action == result.tried[-1] and result.evaluation.success
        else:
            assert result.tried == result.actions
        assert all(v >= 0 for v in result.timings.values())


def _copy(model, tmp_path):
    target = tmp_path / "model"
    shutil.copytree(model, target)
    return target


def test_bad_bundles_budgets_and_methods_are_one_clear_error(run, tmp_path):
    _, model = run
    with pytest.raises(ValueError, match="manifest.json: not found"):
        toolbox.load(tmp_path / "nothing")
    copy = _copy(model, tmp_path)
    (copy / "manifest.json").write_text((model / "manifest.json").read_text()[:100])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        toolbox.load(copy)
    shutil.rmtree(copy)
    copy = _copy(model, tmp_path)
    with open(copy / "SCP.skops", "ab") as handle:
        handle.write(b"\0")
    with pytest.raises(ValueError, match=r"SCP\.skops: checksum mismatch"):
        toolbox.load(copy, "SCP")
    shutil.rmtree(copy)
    copy = _copy(model, tmp_path)
    _as_before_portable_bundles(copy, scikit_learn="0.0.1")
    with pytest.raises(ValueError, match=r"scikit-learn 0\.0\.1 \(this installation: .*\) and predates "
                                         r"portable bundles \(it holds no refit data\); rewrite it"):
        toolbox.load(copy)
    planner = toolbox.load(model, "ConSeqOpt")
    environment = planner.environment("test", 0)
    for budget in (0, 13, 2.5, True):
        with pytest.raises(ValueError, match="The 'budget' parameter must be an int in"):
            planner.select(environment, budget=budget)
    with pytest.raises(ValueError, match="The 'method' parameter must be one of"):
        toolbox.load(model, "no such method")


def test_a_bundle_with_a_type_outside_the_allow_list_is_refused(run, tmp_path):
    import skops.io as sio

    _, model = run
    copy = _copy(model, tmp_path)
    sio.dump({"payload": fractions.Fraction(1, 3)}, copy / "SCP.skops")
    manifest = json.loads((copy / "manifest.json").read_text())
    from toolbox.model import _sha256

    manifest["files"]["SCP.skops"] = _sha256(copy / "SCP.skops")
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"outside the allow-list: \['fractions.Fraction'\]"):
        toolbox.load(copy, "SCP")


def test_plan_command(run):
    _, model = run
    done = subprocess.run([sys.executable, "-m", "toolbox.plan", str(model), "--index", "2"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode in (0, 1), done.stderr
    assert "listed" in done.stdout and "ms" in done.stdout
    bad = subprocess.run([sys.executable, "-m", "toolbox.plan", str(model), "--budget", "0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "budget" in bad.stderr


def _as_before_portable_bundles(folder, scikit_learn=None):
    """The bundle ``folder`` as a run wrote it before portable bundles (schema 1, no refit
    data, no default method), written by ``scikit_learn`` when given."""
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["schema"] = 1
    del manifest["default_method"], manifest["files"]["refit.npz"]
    for entry in manifest["methods"]:
        del entry["refit"], entry["training_score"]
    if scikit_learn is not None:
        manifest["versions"]["scikit-learn"] = scikit_learn
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "refit.npz").unlink()


def _lists(model, method, n):
    planner = toolbox.load(model, method)
    return [planner.select(planner.environment("test", i), budget=3) for i in range(n)]


def _expected(results, method):
    ids = results["action_ids"]
    return [[ids[j] for j in row] for row in results["methods"][method]["test_lists"]]


def test_a_bundle_shipped_without_some_methods_loads_the_others(run, tmp_path):
    _, model = run
    copy = _copy(model, tmp_path)
    (copy / "SCP.skops").unlink()
    assert toolbox.load(copy, "ConSeqOpt").name == "ConSeqOpt"
    _as_before_portable_bundles(copy)
    with pytest.raises(ValueError, match=r"SCP\.skops: listed in the manifest but missing"):
        toolbox.load(copy, "SCP")


def test_a_bundle_without_a_skops_file_refits_it_to_the_run_lists(run, tmp_path):
    results, model = run
    copy = _copy(model, tmp_path)
    for method in METHODS:
        (copy / json.loads((copy / "manifest.json").read_text())["methods"][
            results["model"]["methods"].index(method)]["file"]).unlink()
        assert _lists(copy, method, results["sizes"]["test"]) == _expected(results, method), method
    assert not (copy / "SCP.skops").exists()


@pytest.mark.parametrize("package", ["scikit-learn", "toolbox"])
def test_a_bundle_of_other_versions_refits_and_lists_what_the_run_listed(run, monkeypatch, package):
    results, model = run
    import toolbox.model as bundle_model
    from toolbox import portable

    written = bundle_model.versions()
    monkeypatch.setattr(bundle_model, "versions", lambda: {**written, package: "99.0"})
    skops_read = []
    monkeypatch.setattr(bundle_model, "_estimator", lambda *args: skops_read.append(args))
    refits = []
    refit = portable.refit_estimator
    monkeypatch.setattr(portable, "refit_estimator", lambda *args: refits.append(args) or refit(*args))
    for method in METHODS:
        assert _lists(model, method, results["sizes"]["test"]) == _expected(results, method), method
    assert len(refits) == len(METHODS) and not skops_read


def test_the_stored_training_arrays_are_float32_where_nothing_is_lost(run):
    import numpy as np

    _, model = run
    manifest = json.loads((model / "manifest.json").read_text())
    with np.load(model / "refit.npz", allow_pickle=False) as arrays:
        for entry in manifest["methods"]:
            assert arrays[entry["refit"]["inputs"]].dtype == np.float32, entry["name"]
            assert arrays[entry["refit"]["verify_inputs"]].dtype == np.float32, entry["name"]
            assert arrays[entry["refit"]["outcomes"]].dtype in (np.float32, np.float64), entry["name"]
            assert len(arrays[entry["refit"]["verify_lists"]]) == 8


def test_a_tampered_verification_is_refused_in_one_line(run, tmp_path):
    import numpy as np

    from toolbox.bundle.arrays import write_arrays
    from toolbox.model import _sha256

    _, model = run
    copy = _copy(model, tmp_path)
    manifest = json.loads((copy / "manifest.json").read_text())
    entry = next(m for m in manifest["methods"] if m["name"] == "SCP")
    with np.load(copy / "refit.npz", allow_pickle=False) as loaded:
        arrays = {name: loaded[name] for name in loaded.files}
    lists = arrays[entry["refit"]["verify_lists"]].copy()
    lists[2] = lists[2][::-1]
    arrays[entry["refit"]["verify_lists"]] = lists
    (copy / "refit.npz").write_bytes(write_arrays(arrays))
    manifest["files"]["refit.npz"] = _sha256(copy / "refit.npz")
    manifest["versions"]["scikit-learn"] = "99.0"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(toolbox.BundleError) as refused:
        toolbox.load(copy, "SCP")
    assert str(refused.value) == (f"{copy / 'refit.npz'}: SCP: refitted on this installation, it lists other "
                                  "actions than the run did for verification environment 2 (of 8); the "
                                  "bundle cannot be reproduced here")


def test_the_default_method_is_the_best_learned_on_training_data_only(run, tmp_path):
    results, model = run
    manifest = json.loads((model / "manifest.json").read_text())
    learned = {m["name"]: m["training_score"] for m in manifest["methods"] if m["role"] == "learned"}
    assert all(isinstance(score, float) for score in learned.values()) and len(learned) >= 2
    assert manifest["default_method"] == max(learned, key=learned.get) == results["model"]["default_method"]
    assert toolbox.load(model).name == manifest["default_method"]
    assert all(m["training_score"] is None for m in manifest["methods"] if m["role"] != "learned")
    # another test split (other environments, other outcomes): the same training scores
    other = pipeline.run(load_scenario(write(tmp_path, test=7)), tmp_path / "out", workers=1)
    again = json.loads((tmp_path / "out" / "model" / "manifest.json").read_text())
    assert {m["name"]: m["training_score"] for m in again["methods"] if m["role"] == "learned"} == learned
    assert other["sizes"]["test"] == 7


def test_a_bundle_stays_within_its_size_bound_and_refits_what_it_leaves_out(run, tmp_path, monkeypatch):
    import toolbox.model as bundle_model

    results, model = run
    skops = {f.name: f.stat().st_size for f in model.glob("*.skops")}
    bound = (model / "refit.npz").stat().st_size + 60_000 + sorted(skops.values())[-2]
    monkeypatch.setattr(bundle_model, "MAX_BUNDLE_BYTES", bound)
    monkeypatch.setattr(bundle_model, "MANIFEST_RESERVE", 50_000)
    small = pipeline.run(load_scenario(write(tmp_path)), tmp_path / "out", workers=1)["model"]
    folder = tmp_path / "out" / "model"
    assert small["bytes"] == sum(f.stat().st_size for f in folder.iterdir()) <= bound
    assert small["methods"] == results["model"]["methods"] and not small["left_out"]
    assert small["refit_only"] and len(small["refit_only"]) < len(small["methods"])
    for method in small["refit_only"]:
        assert not (folder / f"{method}.skops").exists()
        if method != "random_order":
            assert _lists(folder, method, 5) == _expected(results, method)[:5], method


def test_plan_without_post_processing_is_refused_where_a_domain_has_none(run):
    _, model = run
    planner = toolbox.load(model, "ConSeqOpt")
    with pytest.raises(ValueError, match="'postprocess' parameter can be False only"):
        planner.plan(planner.environment("test", 0), budget=3, postprocess=False)
    with pytest.raises(ValueError, match="'postprocess' parameter must be a bool"):
        planner.plan(planner.environment("test", 0), budget=3, postprocess="no")
