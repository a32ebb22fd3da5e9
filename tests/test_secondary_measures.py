"""Secondary measures (:class:`toolbox.domain.SecondaryMeasures`): collected from the store per
environment and action, averaged over the action each list executes, written to results.json
and shown in the report only when a domain declares them."""

from __future__ import annotations

import json
import time
from typing import Literal

import numpy as np
import pytest
from pydantic import Field

from toolbox import pipeline, registry
from toolbox.dataset import Dataset, dataset_from_records
from toolbox.domain import Evaluation, SecondaryMeasures
from toolbox.evaluation import build_domain
from toolbox.report.html import render
from toolbox.results import executed_measures
from toolbox.scenario import load_scenario
from toolbox.scenario.schema import StrictModel
from toolbox.store import EnvironmentRecord, Store

from tests.test_domains import CoinDomain


class TimedCoinConfig(StrictModel):
    kind: Literal["timed_coin_test"]
    n_actions: int = Field(5, ge=2)


class TimedCoinDomain(CoinDomain):
    """A coin succeeds when its draw is > 0.4, costs ``1 + i`` and lasts ``10 * draw`` (NaN
    when it fails), beside a replayable path that is never loaded for the measures."""

    secondary_measures = {"duration_s": "duration (s)"}

    def evaluate(self, environment, action_ids):
        t0 = time.perf_counter()
        out = []
        for a in action_ids:
            i = 0 if a == "coin0_again" else int(a[4:])
            ok = bool(environment[i] > 0.4)
            duration = 10 * environment[i] if ok else np.nan
            out.append(Evaluation(cost=1.0 + i if ok else 50.0, success=ok, time_s=time.perf_counter() - t0,
                                  status="heads" if ok else "tails",
                                  arrays={"duration_s": np.array([duration]), "path": np.ones((4, 2))}))
        return out


SCENARIO = """\
name: timed
random_seed: 5
train: 40
test: 25
slots: 2
domain: {kind: timed_coin_test, n_actions: 5}
methods:
  - {kind: conseqopt_classifier}
  - {kind: static_greedy}
  - {kind: reference, action: coin0_again}
report: {recordings: 0, bootstrap_resamples: 200}
"""


@pytest.fixture
def timed_run(tmp_path):
    registry.register("timed_coin_test", config="tests.test_secondary_measures:TimedCoinConfig",
                      domain="tests.test_secondary_measures:TimedCoinDomain")
    try:
        path = tmp_path / "timed.yaml"
        path.write_text(SCENARIO)
        scenario = load_scenario(path)
        results = pipeline.run(scenario, tmp_path / "out", workers=1)
        yield scenario, results, tmp_path / "out"
    finally:
        registry.unregister("timed_coin_test")


def toy(cost, success, duration) -> Dataset:
    cost, success = np.asarray(cost, float), np.asarray(success, bool)
    n, m = cost.shape
    return Dataset(split="test", action_ids=tuple(f"a{j}" for j in range(m)), n_library=m, cost=cost,
                   success=success, time_s=np.zeros((n, m)), status=(("",) * m,) * n, X=np.zeros((n, 1)),
                   F=None, info=({},) * n, secondary={"duration_s": np.asarray(duration, float)})


def test_the_executed_action_is_the_cheapest_success_and_failures_and_nan_are_left_out():
    cost = [[3.0, 1.0, 50.0], [2.0, 50.0, 1.0], [50.0, 50.0, 50.0], [1.0, 2.0, 3.0]]
    success = [[1, 1, 0], [1, 0, 1], [0, 0, 0], [1, 1, 1]]
    duration = [[30.0, 10.0, 99.0], [20.0, 99.0, 5.0], [99.0, 99.0, 99.0], [np.nan, 7.0, 8.0]]
    lists = np.tile([0, 1, 2], (4, 1))
    out = executed_measures(lists, toy(cost, success, duration), 0.95, 100)
    # k=1: a0 on rows 0, 1 (row 2 failed, row 3 has no duration); k=2: a1, a0; k=3: a1, a2
    assert out["duration_s"]["n"] == [2, 2, 2]
    assert out["duration_s"]["mean"] == pytest.approx([25.0, 15.0, 7.5])
    assert out["cost"]["n"] == [3, 3, 3] and out["cost"]["mean"] == pytest.approx([2.0, 4 / 3, 1.0])
    low, high = out["duration_s"]["low"][0], out["duration_s"]["high"][0]
    assert low <= 25.0 <= high
    changed = np.array(duration)
    changed[0, 1] = 20.0  # the action row 0 executes from k = 2 on
    assert executed_measures(lists, toy(cost, success, changed), 0.95, 100)["duration_s"]["mean"] == \
        pytest.approx([25.0, 20.0, 12.5])
    changed = np.array(duration)
    changed[0, 2] = changed[2, 0] = 1e6  # a failed action and a failed list: no change
    assert executed_measures(lists, toy(cost, success, changed), 0.95, 100)["duration_s"] == out["duration_s"]


def test_a_list_that_never_succeeds_has_no_mean():
    out = executed_measures(np.array([[0]]), toy([[50.0]], [[0]], [[np.nan]]), 0.95, 50)
    assert out["duration_s"] == {"mean": [None], "low": [None], "high": [None], "n": [0]}


def test_the_store_loads_only_the_named_arrays(tmp_path):
    record = EnvironmentRecord(split="test", index=0, action_ids=("a", "b"), cost=np.ones(2),
                               success=np.ones(2, bool), time_s=np.zeros(2), status=("", ""),
                               arrays={"a": {"d": np.array([2.0]), "path": np.ones((3, 3))},
                                       "b": {"path": np.ones((3, 3))}})
    with Store(tmp_path / "s.sqlite") as store:
        store.put("k", record)
        assert {a: set(v) for a, v in store.get("k", "test", 0, array_names=["d"]).arrays.items()} == {"a": {"d"}}
        assert store.get("k", "test", 0).arrays == {}
        assert set(store.get("k", "test", 0, with_arrays=True).arrays["b"]) == {"path"}
        data = dataset_from_records("test", [store.get("k", "test", 0, array_names=["d"])], ("b", "a"), 2,
                                    secondary=["d"])
    assert np.isnan(data.secondary["d"][0, 0]) and data.secondary["d"][0, 1] == 2.0
    assert data.rows(np.array([0, 0])).secondary["d"].shape == (2, 2)


def test_results_carry_the_measures_of_every_method_and_the_report_shows_them(timed_run):
    scenario, results, out = timed_run
    assert isinstance(build_domain(scenario), SecondaryMeasures)
    assert results["secondary_measures"] == {"duration_s": "duration (s)"}
    stored = json.loads((out / "results.json").read_text())
    assert stored["secondary_measures"] == results["secondary_measures"]
    key = results["evaluation"]["key"]
    with Store(out / "store.sqlite") as store:
        records = [store.get(key, "test", i, with_arrays=True) for i in range(scenario.test)]
    for name, m in stored["methods"].items():  # references and oracles too
        assert set(m["secondary"]) == {"cost", "duration_s"}, name
        lists = np.asarray(m["test_lists"])
        for k in range(scenario.slots):
            durations = []
            for record, listed in zip(records, lists[:, : k + 1]):
                ids = [(record.cost[j], record.action_ids[j]) for j in listed if record.success[j]]
                if ids:
                    durations.append(float(record.arrays[min(ids)[1]]["duration_s"][0]))
            assert m["secondary"]["duration_s"]["n"][k] == len(durations)
            assert m["secondary"]["duration_s"]["mean"][k] == pytest.approx(np.mean(durations), rel=1e-5)
    page = render(stored)
    assert "Execution time, other measures" in page and "duration (s)" in page
    assert results["evaluation"]["reused"] == 0
    again = pipeline.run(scenario, out, workers=1)
    assert again["evaluation"]["evaluated"] == 0
    assert again["methods"]["oracle"]["secondary"] == results["methods"]["oracle"]["secondary"]


def test_without_declared_measures_there_is_no_table(timed_run):
    _, _, out = timed_run
    plain = json.loads((out / "results.json").read_text())
    del plain["secondary_measures"]
    for m in plain["methods"].values():
        del m["secondary"]
    assert "Execution time, other measures" not in render(plain)
