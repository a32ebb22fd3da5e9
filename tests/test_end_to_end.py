"""Both robot domains through the whole pipeline, small: evaluation, learning, closed loop,
report assets (pictures, recordings, scene files) and the offline report."""

import json

import numpy as np
import pytest

from tests.conftest import external_references
from toolbox import pipeline
from toolbox.evaluation import build_domain
from toolbox.report import write_report
from toolbox.scenario import load_scenario

MANIPULATION = """\
name: tiny_arm
random_seed: 5
train: 6
test: 3
slots: 2
domain:
  kind: manipulation
  seeds: {n_left: 3, n_right: 3}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt}
  - {kind: static_greedy}
  - {kind: reference, action: straight_line, name: No Seed}
report: {recordings: 1, bootstrap_resamples: 200}
"""

NAVIGATION = """\
name: tiny_rover
random_seed: 3
train: 48
test: 4
slots: 5
domain:
  kind: navigation
  map: {kind: procedural, size_cells: 96, n_train_maps: 2, n_test_maps: 2}
  rover: {min_start_goal_distance_m: 15.0, max_start_goal_distance_m: 35.0, max_steps: 80}
  features: {kind: rover_frame, per_action: true}
methods:
  - kind: conseqopt_classifier
    name: ConSeqOpt (SVM)
    estimator: {kind: slack_svm}
  - {kind: conseqopt_regressor, name: regression, aggregate: min, max_train_actions: 20}
evaluation: {closed_loop_slots: [2, 5]}
report: {recordings: 1, bootstrap_resamples: 200}
"""


def _run(tmp_path, text, name):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    out = tmp_path / name
    results = pipeline.run(load_scenario(path), out, workers=1)
    html = write_report(out, results).read_text()
    assert not external_references(html)
    return results, out, html


def test_manipulation_end_to_end(tmp_path):
    results, out, html = _run(tmp_path, MANIPULATION, "arm")
    assert results["sizes"]["n_actions"] == 6 and results["action_ids"][-1] == "straight_line"
    success = results["library"]["test"]
    from toolbox.store import Store  # the run's own success flags, read back independently

    library = results["action_ids"][:results["sizes"]["n_actions"]]
    with Store(out / "store.sqlite") as store:
        rows = [store.get(results["evaluation"]["key"], "test", i) for i in range(3)]
    flags = np.array([[row.success[row.action_ids.index(a)] for a in library] for row in rows])
    assert success["environments"] == 3 and success["some_action_succeeds"] == flags.any(axis=1).mean()
    assert (out / "scenes" / "test_000.sdf").read_text().lstrip().startswith("<?xml")
    recordings = [a for a in results["assets"] if a["kind"] == "recording"]
    assert len(recordings) == 1 and (out / recordings[0]["path"]).stat().st_size > 100_000
    assert "Meshcat recordings" in html and "scenes/" in html


def test_navigation_end_to_end(tmp_path):
    results, out, html = _run(tmp_path, NAVIGATION, "rover")
    closed = results["closed_loop"]
    assert set(closed) == {"2", "5"}
    for budget in closed.values():
        assert len(budget["runs"]) == 4
        summary = budget["summary"]["methods"]
        assert set(summary) == {"ConSeqOpt (SVM)", "regression", "static greedy", "green_kelly",
                                "random_order", "oracle"}
        assert all(np.isfinite(m["mean_cost"]) for m in summary.values())
    # the oracle's runs do not depend on N
    assert [r["results"]["oracle"] for r in closed["2"]["runs"]] == \
        [r["results"]["oracle"] for r in closed["5"]["runs"]]
    pictures = {a["path"] for a in results["assets"] if a["kind"] == "image"}
    assert {"pictures/overhead.png", "pictures/cost.png", "pictures/textons.png"} <= pictures
    recordings = [a for a in results["assets"] if a["kind"] == "recording"]
    assert len(recordings) == 1 and (out / recordings[0]["path"]).exists()
    assert "Closed loop" in html
    json.loads((out / "results.json").read_text())


@pytest.mark.slow
def test_navigation_pool_gives_the_serial_results(tmp_path):
    """Closed-loop runs go to the workers method by method (the built-in baselines first,
    each method once it is fitted); the merged runs must not depend on that."""
    from tests.test_pipeline import comparable

    path = tmp_path / "rover.yaml"
    path.write_text(NAVIGATION.replace("report: {recordings: 1", "report: {recordings: 0")
                    .replace("closed_loop_slots: [2, 5]}",
                             "closed_loop_slots: [2, 5], dagger_rounds: 2, dagger_runs: 3}")
                    .replace("max_train_actions: 20}", "max_train_actions: 20, closed_loop_slots: [5]}"))
    serial = pipeline.run(load_scenario(path), tmp_path / "serial", workers=1)
    pool = pipeline.run(load_scenario(path), tmp_path / "pool", workers=2)
    assert list(pool["closed_loop"]["5"]["runs"][0]["results"]) == [
        "ConSeqOpt (SVM)", "regression", "static greedy", "green_kelly", "random_order", "oracle"]
    assert comparable(pool) == comparable(serial)
    assert "regression" not in pool["closed_loop"]["2"]["summary"]["methods"]  # only at N = 5
    # DAgger: each round adds the states the method itself visited from 3 training pairs
    per_run = 8  # training_states.states_per_run default
    for name in ("ConSeqOpt (SVM)", "regression"):
        rounds = serial["methods"][name]["dagger"]
        assert [r["round"] for r in rounds] == [1, 2]
        assert [r["states_added"] for r in rounds] == [3 * per_run] * 2
        assert [r["training_states"] for r in rounds] == [48 + 3 * per_run, 48 + 6 * per_run]
    html = write_report(tmp_path / "serial", serial).read_text()
    assert "DAgger rounds" in html and f"round 2 +{3 * per_run} states → {48 + 6 * per_run}" in html


class _Probe:
    """A policy that reads only context features and notes what it was given."""

    features = "X"

    def __init__(self):
        self.saw_f, self.budgets = [], set()

    def __call__(self, features, n_slots):
        self.budgets.add(n_slots)
        self.saw_f.append(features.F is not None)
        return np.arange(5)


def test_context_only_policy_is_not_given_per_action_features(tmp_path):
    path = tmp_path / "rover.yaml"
    path.write_text(NAVIGATION)
    domain = build_domain(load_scenario(path))
    probe = _Probe()
    domain.closed_loop("test", [0], {"probe": probe}, 5, builtins=())
    assert probe.saw_f and not any(probe.saw_f)
    assert probe.budgets == {5}  # the policy is told the budget: it may fill only that prefix


@pytest.mark.slow
def test_two_plain_pool_runs_of_the_arm_give_identical_numbers(tmp_path):
    """Deterministic budgets, seeded per environment: the fallback planner included, two runs
    on two worker processes give the same results.json numbers."""
    from tests.test_pipeline import comparable

    path = tmp_path / "arm.yaml"
    path.write_text(MANIPULATION.replace("fallback: {enabled: false}", "fallback: {enabled: true}")
                    .replace("report: {recordings: 1,", "report: {recordings: 0, fallback_action: rrt_connect,"))
    first = pipeline.run(load_scenario(path), tmp_path / "a", workers=2)
    second = pipeline.run(load_scenario(path), tmp_path / "b", workers=2)
    def numbers(results):  # cost_with_fallback adds the fallback's measured compute time
        for m in results["methods"].values():
            m["slots"].pop("cost_with_fallback")
        return {k: v for k, v in comparable(results).items() if k not in ("model", "scenario")}

    assert "rrt_connect" in first["action_ids"]
    assert numbers(first) == numbers(second)
