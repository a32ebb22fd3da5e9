"""Closed-loop runs on the test split, and DAgger-style rounds, for domains that act.

A domain with a closed loop (:class:`toolbox.domain.ClosedLoopDomain`, the rover) drives
its test runs with every fitted method that acts from features alone, beside its own
built-in policies, at every budget N. Runs travel to the workers in chunks as plain data;
results are merged in run order, every failure is charged the worst outcome of its run
(:func:`charge_failures`), and every method is summarized against the baseline the
domain declares.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping
from concurrent.futures import Executor

import numpy as np

from toolbox import conseqopt as co
from toolbox.scenario import model as sc
from toolbox.dataset import Dataset, dataset_from_records
from toolbox.evaluation import domain_for, evaluated_record
from toolbox.methods import FittedMethod, MethodPolicy
from toolbox.parallel import Tasks, completed, window
from toolbox.progress import bar
from toolbox.store import EnvironmentRecord, as_stored

log = logging.getLogger("toolbox")


RECORDED_RUNS = 16
"""Closed-loop runs whose driven paths are kept in results.json (for pictures and replays)."""


def closed_loop_task(scenario_json: str, split: str, indices: list[int],
                     policies: Mapping[str, MethodPolicy], budgets: list[int],
                     record_paths: bool, builtins: tuple[str, ...] | None = None,
                     method_budgets: Mapping[str, list[int]] | None = None) -> dict[int, dict]:
    """The unit of parallel closed-loop work: some runs of some methods, every budget, in one
    worker. ``builtins`` picks the domain's built-in baselines (None: all of them);
    ``method_budgets`` limits a method to some budgets (default: all)."""
    domain = domain_for(scenario_json)
    extra = {} if builtins is None else {"builtins": builtins}
    out = {}
    for n in budgets:
        active = {k: p for k, p in policies.items()
                  if method_budgets is None or method_budgets.get(k) is None or n in method_budgets[k]}
        if active or builtins is None or builtins:
            out[n] = domain.closed_loop(split, indices, active, n, record_paths=record_paths, **extra)
    return out


class ClosedLoop:
    """Every closed-loop run of the test split, every budget, submitted in groups of methods.

    Each :meth:`submit` queues chunks of runs for a group of methods on the executor: the
    built-in baselines need no fitting, so they start first and run while the main process
    fits; the fitted methods follow as one group (each group recomputes its runs' start/goal
    pairs and goal fields). :meth:`collect` waits for all of them, merges the runs and then
    charges failures (:func:`charge_failures`, over every method of the run). A run's result
    for one method does not depend on which other methods share its task, so the grouping
    changes no number.
    """

    def __init__(self, scenario: sc.Scenario, n_runs: int, executor: Executor, baseline: str,
                 fixed_list: str | None = None):
        self.scenario, self.n_runs, self.executor = scenario, n_runs, executor
        self.baseline, self.fixed_list = baseline, fixed_list
        self.budgets = scenario.closed_loop_budgets
        chunk = max(1, min(RECORDED_RUNS, -(-n_runs // max(1, 2 * window(executor)))))
        self.chunks = [list(range(i, min(i + chunk, n_runs))) for i in range(0, n_runs, chunk)]
        self._scenario_json = scenario.model_dump_json()
        self._tasks = Tasks(executor)
        self._submitted = 0
        self._names: list[str] = []
        self._start = time.perf_counter()
        self.wall_s = 0.0

    def submit(self, policies: Mapping[str, MethodPolicy], builtins: tuple[str, ...] | None,
               method_budgets: Mapping[str, list[int] | None] | None = None) -> None:
        self._names += list(policies)
        for c in self.chunks:
            self._tasks.add(f"closed-loop runs {c[0]}-{c[-1]}", closed_loop_task, self._scenario_json,
                            "test", c, dict(policies), self.budgets, c[0] < RECORDED_RUNS, builtins,
                            method_budgets)
            self._submitted += 1

    def cancel(self) -> None:
        self._tasks.cancel()

    def collect(self) -> dict[str, dict]:
        runs: dict[int, dict[int, dict]] = {n: {} for n in self.budgets}
        header: dict[int, dict] = {}
        methods: dict[int, list[str]] = {n: [] for n in self.budgets}
        total = self.n_runs * self._submitted // max(1, len(self.chunks))  # runs x method groups
        with bar(total=total, desc="closed-loop runs", unit="run") as shown:
            for part in self._tasks.as_completed():
                for n, chunk in part.items():
                    header.setdefault(n, {k: v for k, v in chunk.items() if k not in ("runs", "methods")})
                    methods[n] += [m for m in chunk["methods"] if m not in methods[n]]
                    for record in chunk["runs"]:
                        mine = runs[n].setdefault(record["index"], {**record, "results": {}})
                        mine["results"].update(record["results"])
                shown.update(len(next(iter(part.values()))["runs"]) if part else 0)
        self.wall_s = time.perf_counter() - self._start
        confidence, resamples = self.scenario.report.confidence, self.scenario.report.bootstrap_resamples
        out = {}
        for n in self.budgets:
            # policies in the order they were fitted, then the domain's built-in baselines
            order = [m for m in self._names if m in methods[n]] + [m for m in methods[n] if m not in self._names]
            merged = {**header[n], "methods": order,
                      "runs": [_ordered_results(runs[n][i], order) for i in sorted(runs[n])]}
            charge_failures(merged)
            merged["summary"] = summarize_closed_loop(merged, self.baseline, confidence, resamples,
                                                      fixed_list=self.fixed_list)
            out[str(n)] = merged
        return out


def charge_failures(runs: Mapping) -> None:
    """Failing is the worst outcome of a run: in place, on every run (one start and goal pair
    at one budget) that some method failed, each method that failed is charged the highest
    charge of any method on that run, finished or not.

    Invariant, on every run: every failed result's ``traversal_cost`` is >= every finished
    result's (the oracle's included) and >= its own charge (for the rover: driven cost + a
    factor >= 1 times the cost-to-go from where it stopped), and all failures of the run are
    charged the same, so no failure is cheaper for having stopped early. The own charge is
    kept as ``own_cost``. Idempotent: finished results and own charges do not change.
    """
    for record in runs["runs"]:
        results = record["results"]
        if all(r["success"] for r in results.values()):
            continue
        worst = max(float(r.get("own_cost", r["traversal_cost"])) for r in results.values())
        for name, result in results.items():
            if not result["success"]:  # a new dict: a result may be shared between budgets
                own = float(result.get("own_cost", result["traversal_cost"]))
                results[name] = {**result, "traversal_cost": worst, "own_cost": own}


def _ordered_results(record: dict, order: list[str]) -> dict:
    return {**record, "results": {m: record["results"][m] for m in order}}


def _ratio_ci(a: np.ndarray, b: np.ndarray, confidence: float, resamples: int,
              groups: np.ndarray | None = None) -> dict:
    """(mean(a) - mean(b)) / mean(b) in percent, with a paired bootstrap CI over runs; with
    ``groups`` (the map of each run) also one that resamples whole maps."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), size=(resamples, len(a)))
    boot = 100 * (a[idx].mean(axis=1) - b[idx].mean(axis=1)) / b[idx].mean(axis=1)
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(boot, [tail, 100 - tail])
    out = {"percent": float(100 * (a.mean() - b.mean()) / b.mean()), "low": float(low),
           "high": float(high)}
    if groups is not None and len(np.unique(groups)) > 1:
        names = np.unique(groups)
        sum_a = np.array([a[groups == g].sum() for g in names])
        sum_b = np.array([b[groups == g].sum() for g in names])
        pick = np.random.default_rng(0).integers(0, len(names), size=(resamples, len(names)))
        boot = 100 * (sum_a[pick].sum(axis=1) - sum_b[pick].sum(axis=1)) / sum_b[pick].sum(axis=1)
        low, high = np.percentile(boot, [tail, 100 - tail])
        out["maps_resampled"] = {"low": float(low), "high": float(high), "maps": int(len(names))}
    return out


def summarize_closed_loop(runs: Mapping, baseline: str, confidence: float = 0.95,
                          resamples: int = 2000, fixed_list: str | None = None) -> dict:
    """Per method over the same runs: mean traversal cost (all runs, failures charged their
    penalty; and over the runs every method finished), success rate, and the paired
    percentage difference against ``baseline`` and against the best fixed list
    (``fixed_list``, static greedy) with bootstrap CIs over runs and over maps."""
    methods = list(runs["methods"])
    cost = {m: np.array([r["results"][m]["traversal_cost"] for r in runs["runs"]]) for m in methods}
    ok = {m: np.array([r["results"][m]["success"] for r in runs["runs"]], dtype=bool) for m in methods}
    all_ok = np.logical_and.reduce([ok[m] for m in methods]) if methods else np.zeros(0, bool)
    maps = (np.array([r["map_index"] for r in runs["runs"]])
            if all("map_index" in r for r in runs["runs"]) else None)
    fixed_list = fixed_list if fixed_list in cost else None
    out = {"runs": len(runs["runs"]), "finished_by_all": int(all_ok.sum()), "baseline": baseline,
           "fixed_list": fixed_list, "methods": {}}
    for m in methods:
        mean, low, high = co.bootstrap_ci(cost[m], confidence, resamples, random_state=0)
        entry = {"mean_cost": float(mean), "low": float(low), "high": float(high),
                 "success_rate": float(ok[m].mean()),
                 "mean_cost_finished_by_all": float(cost[m][all_ok].mean()) if all_ok.any() else None}
        if baseline in cost and len(cost[m]):
            entry["vs_baseline"] = _ratio_ci(cost[m], cost[baseline], confidence, resamples, maps)
            if all_ok.sum() > 1:
                entry["vs_baseline_finished_by_all"] = _ratio_ci(cost[m][all_ok], cost[baseline][all_ok],
                                                                 confidence, resamples)
        if fixed_list is not None and m != fixed_list and len(cost[m]):
            entry["vs_fixed_list"] = _ratio_ci(cost[m], cost[fixed_list], confidence, resamples, maps)
        out["methods"][m] = entry
    return out


def dagger_task(scenario_json: str, run_indices: list[int], policy: MethodPolicy, n_slots: int,
                action_ids: tuple[str, ...]) -> tuple[int, list[EnvironmentRecord]]:
    """The unit of parallel DAgger work: the training states a fitted policy visits from some
    start/goal pairs, evaluated like stored environments (features rounded to float32 as the
    store keeps them, so aggregated and stored rows agree)."""
    domain = domain_for(scenario_json)
    records = []
    for state in domain.policy_states("train", run_indices, policy, n_slots):
        record = evaluated_record(domain, state, "train", -1, action_ids)
        records.append(dataclasses.replace(record, arrays={}, X=as_stored(record.X),
                                           F=as_stored(record.F)))
    return run_indices[0], records


def run_dagger(scenario: sc.Scenario, method: FittedMethod, train: Dataset, executor: Executor) -> None:
    """DAgger-style rounds (Ross et al. 2011): roll the fitted method out from training
    start/goal pairs, evaluate every library action on the states it visits, add them to the
    method's training data and refit. The states a method visits depend on the method, so
    they are not stored; the same scenario and seed give the same states."""
    settings = scenario.evaluation
    scenario_json = scenario.model_dump_json()
    data = train
    chunks = [list(range(i, min(i + 8, settings.dagger_runs))) for i in range(0, settings.dagger_runs, 8)]
    for round_ in range(1, settings.dagger_rounds + 1):
        t0 = time.perf_counter()
        policy = method.policy()
        tasks = ((dagger_task, scenario_json, c, policy, scenario.slots, data.action_ids) for c in chunks)
        parts = sorted(completed(executor, tasks, window(executor),
                                 describe=lambda task: f"DAgger runs {task[2][0]}-{task[2][-1]}"),
                       key=lambda part: part[0])
        records = [record for _, part in parts for record in part]
        added = dataset_from_records("train", records, data.action_ids, data.n_library)
        rollout_s = time.perf_counter() - t0
        data = data.concat(added)
        method.fit(data)
        method.dagger.append({"round": round_, "states_added": added.n, "training_states": data.n,
                              "rollout_s": rollout_s, "fit_s": method.fit_s})
        log.info("DAgger round %d of %s: %d states visited, refitted on %d in %.1f s", round_,
                 method.name, added.n, data.n, method.fit_s)
