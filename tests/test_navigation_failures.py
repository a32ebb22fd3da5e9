"""Failure accounting of the rover's closed loop: a failed run is the worst outcome of its run.

Real rover runs on small maps with a short step limit (so some runs fail by the step limit or
get stuck and others finish), merged by the pipeline's :class:`ClosedLoop` as a study would.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.navigation.helpers import small_config
from toolbox import scenario as sc
from toolbox.closed_loop import ClosedLoop, charge_failures
from toolbox.parallel import InProcessExecutor

BUDGETS = [2, 8]


@pytest.fixture(scope="module")
def closed() -> dict:
    navigation = small_config(rover={"max_steps": 40}).model_dump(mode="json")
    scenario = sc.Scenario.model_validate({
        "name": "failures", "random_seed": 4, "train": 8, "test": 8, "slots": max(BUDGETS),
        "domain": navigation, "methods": [{"kind": "static_greedy"}],
        "evaluation": {"closed_loop_slots": BUDGETS}, "report": {"bootstrap_resamples": 100}})
    loop = ClosedLoop(scenario, scenario.test, InProcessExecutor(), baseline="green_kelly")
    loop.submit({}, None)  # the built-in policies: Green–Kelly, random order, the oracle
    return loop.collect()


def test_a_failed_run_costs_at_least_every_result_of_its_run(closed):
    factor = small_config().failure_penalty.run_cost_to_go_factor
    failed = raised = 0
    for table in closed.values():
        for run in table["runs"]:
            results = run["results"].values()
            worst_finished = max((r["traversal_cost"] for r in results if r["success"]), default=-np.inf)
            worst_own = max(r.get("own_cost", r["traversal_cost"]) for r in results)
            for r in results:
                if r["success"]:
                    assert "own_cost" not in r and r["traversal_cost"] == r["driven_cost"]
                    continue
                failed += 1
                assert r["status"] in ("stuck", "step_limit")
                own = r["own_cost"]
                assert own == pytest.approx(r["driven_cost"] + factor * r["remaining_cost_to_go"])
                assert r["traversal_cost"] >= worst_finished  # never cheaper than finishing
                assert r["traversal_cost"] == worst_own >= own  # all failures of a run alike
                raised += r["traversal_cost"] > own
    # the runs hold real failures beside successes, and the charge changed some of them
    assert failed and raised
    assert any(r["success"] for t in closed.values() for run in t["runs"] for r in run["results"].values())


def test_the_summary_reads_the_charged_costs_and_success_rates(closed):
    for table in closed.values():
        runs = table["runs"]
        for name, entry in table["summary"]["methods"].items():
            cost = [run["results"][name]["traversal_cost"] for run in runs]
            ok = [run["results"][name]["success"] for run in runs]
            assert entry["mean_cost"] == pytest.approx(np.mean(cost))
            assert entry["success_rate"] == pytest.approx(np.mean(ok))


def test_charging_is_idempotent_and_leaves_shared_results_alone(closed):
    table = closed[str(BUDGETS[0])]
    before = {run["index"]: {m: dict(r) for m, r in run["results"].items()} for run in table["runs"]}
    charge_failures(table)
    assert {run["index"]: run["results"] for run in table["runs"]} == before
    shared = {"traversal_cost": 5.0, "success": False}
    runs = {"runs": [{"results": {"a": shared, "b": {"traversal_cost": 9.0, "success": True}}}]}
    charge_failures(runs)
    assert runs["runs"][0]["results"]["a"] == {"traversal_cost": 9.0, "success": False, "own_cost": 5.0}
    assert shared == {"traversal_cost": 5.0, "success": False}
