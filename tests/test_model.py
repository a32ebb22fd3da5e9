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
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["versions"]["scikit-learn"] = "0.0.1"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"scikit-learn 0\.0\.1 \(this installation: "):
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


def test_a_bundle_shipped_without_some_methods_loads_the_others(run, tmp_path):
    _, model = run
    copy = _copy(model, tmp_path)
    (copy / "SCP.skops").unlink()
    assert toolbox.load(copy, "ConSeqOpt").name == "ConSeqOpt"
    with pytest.raises(ValueError, match=r"SCP\.skops: listed in the manifest but missing"):
        toolbox.load(copy, "SCP")


def test_plan_without_post_processing_is_refused_where_a_domain_has_none(run):
    _, model = run
    planner = toolbox.load(model, "ConSeqOpt")
    with pytest.raises(ValueError, match="'postprocess' parameter can be False only"):
        planner.plan(planner.environment("test", 0), budget=3, postprocess=False)
    with pytest.raises(ValueError, match="'postprocess' parameter must be a bool"):
        planner.plan(planner.environment("test", 0), budget=3, postprocess="no")
