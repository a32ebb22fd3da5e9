"""What a run found, as plain data: per-slot metrics of every method with confidence
intervals, the gap to the oracle, latencies, library facts and the anytime view; and the
atomic writing of ``results.json``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from toolbox import conseqopt as co
from toolbox.comparisons import context_headroom, room_captured, versus_fixed_list
from toolbox.dataset import Dataset
from toolbox.files import atomic_write_text
from toolbox.methods import FittedMethod
from toolbox.scenario import model as sc
from toolbox.scenario.loading import scenario_error
from toolbox.version import code_version

RESULTS_SCHEMA = 1
"""Version of the layout of ``results.json``."""


def latency_ms(method: FittedMethod, data: Dataset, max_queries: int = 100) -> dict[str, float]:
    """Prediction time of one query (one environment at a time), in ms."""
    times = []
    for i in range(min(data.n, max_queries)):
        t0 = time.perf_counter()
        method.predict(data, np.array([i]))
        times.append(time.perf_counter() - t0)
    arr = 1e3 * np.asarray(times)
    return {"median": float(np.median(arr)), "p90": float(np.percentile(arr, 90)),
            "queries": len(times)}


def query_latency_ms(lists: np.ndarray, data: Dataset, predict_ms: float) -> dict[str, float]:
    """What one query costs at test time: features + prediction + evaluating the listed
    actions in order until one succeeds (measured evaluation times), per test environment."""
    if not all("features_s" in i for i in data.info):  # stored by an older version: not measured
        return {"median": None, "p90": None, "features_median": None, "predict": predict_ms}
    features_ms = np.array([1e3 * float(i["features_s"]) for i in data.info])
    rows = np.arange(data.n)[:, None]
    success = data.success[rows, lists]
    first = np.where(success.any(axis=1), success.argmax(axis=1), lists.shape[1] - 1)
    mask = np.arange(lists.shape[1])[None, :] <= first[:, None]
    total = features_ms + predict_ms + 1e3 * (data.time_s[rows, lists] * mask).sum(axis=1)
    return {"median": float(np.median(total)), "p90": float(np.percentile(total, 90)),
            "features_median": float(np.median(features_ms)), "predict": predict_ms}


def anytime(lists: np.ndarray, data: Dataset) -> dict[str, list[float]]:
    """Try a list's actions in order and stop at the first success: cost of quality.

    For every budget k = 1..K: the mean number of actions evaluated per query, the mean
    measured compute seconds they took (the stored evaluation times), the failures, and the
    mean cost of what is returned (``first_success_cost``: the first success's cost, where
    none of the first k succeeds the cheapest of them, as in best of k), which is what
    ``plan(mode="first")`` returns where the slot metrics measure best of k.
    """
    rows = np.arange(data.n)[:, None]
    success = data.success[rows, lists]
    times = data.time_s[rows, lists]
    costs = data.cost[rows, lists]
    first = np.where(success.any(axis=1), success.argmax(axis=1), lists.shape[1])
    first_cost = costs[np.arange(data.n), np.minimum(first, lists.shape[1] - 1)]
    out = {"actions_per_query": [], "compute_s_per_query": [], "failures": [], "first_success_cost": []}
    for k in range(1, lists.shape[1] + 1):
        used = np.minimum(first + 1, k)
        mask = np.arange(lists.shape[1])[None, :] < used[:, None]
        out["actions_per_query"].append(float(used.mean()))
        out["compute_s_per_query"].append(float((times * mask).sum(axis=1).mean()))
        out["failures"].append(int((first >= k).sum()))
        returned = np.where(first < k, first_cost, costs[:, :k].min(axis=1))
        out["first_success_cost"].append(float(returned.mean()))
    return out


def executed_measures(lists: np.ndarray, data: Dataset, confidence: float,
                      resamples: int) -> dict[str, dict[str, list]]:
    """Per secondary measure and budget k = 1..K: mean and bootstrap CI of the measure of the
    action the first k slots execute (the cheapest successful one, as ``best_cost`` takes the
    cheapest), over the environments where one of them succeeds and the measure is finite
    (``n`` of them). ``"cost"`` is the executed cost over the environments where the list
    succeeds, to read beside them."""
    rows = np.arange(data.n)
    cost = np.where(data.success[rows[:, None], lists], data.cost[rows[:, None], lists], np.inf)
    columns = [lists[rows, cost[:, :k].argmin(axis=1)] for k in range(1, lists.shape[1] + 1)]
    succeeded = [np.isfinite(cost[:, :k]).any(axis=1) for k in range(1, lists.shape[1] + 1)]
    out = {}
    for name, values in {"cost": data.cost, **data.secondary}.items():
        d = {"mean": [], "low": [], "high": [], "n": []}
        for executed, ok in zip(columns, succeeded):
            v = values[rows, executed][ok]
            v = v[np.isfinite(v)]
            d["n"].append(int(v.size))
            if not v.size:
                for key in ("mean", "low", "high"):
                    d[key].append(None)
                continue
            for key, x in zip(("mean", "low", "high"),
                              co.bootstrap_ci(v, confidence, resamples, random_state=0)):
                d[key].append(float(x))
        out[name] = d
    return out


def library_statistics(data: Dataset, n_known: int | None = None) -> dict:
    """Facts about a split that say whether the library (its first ``n_known`` actions, the
    ones methods train on) leaves room for learning."""
    n_known = data.n_library if n_known is None else n_known
    cost, success = data.library_cost()[:, :n_known], data.library_success()[:, :n_known]
    best = cost.argmin(axis=1)
    counts = np.bincount(best, minlength=n_known)
    stats = {
        "environments": data.n,
        "some_action_succeeds": float(success.any(axis=1).mean()),
        "most_frequent_best_action": data.action_ids[int(counts.argmax())],
        "most_frequent_best_share": float(counts.max() / data.n),
        "best_single_action": data.action_ids[int(success.mean(axis=0).argmax())],
        "best_single_action_success": float(success.mean(axis=0).max()),
        "action_success_rate": {a: float(s) for a, s in zip(data.action_ids, data.success.mean(axis=0))},
        "references": {},
    }
    for j, ref in enumerate(data.action_ids[data.n_library:], start=data.n_library):
        stats["references"][ref] = {"failure_rate": float(1 - data.success[:, j].mean()),
                                    "failures": int((~data.success[:, j]).sum()),
                                    "mean_cost": float(data.cost[:, j].mean())}
    return stats


def _curves(lists: np.ndarray, outcomes: np.ndarray, objective, success: np.ndarray,
            available: int) -> co.SlotCurves:
    """Slot curves whose regret counts only the columns the method may list."""
    curves = co.slot_curves(lists, outcomes, objective, success)
    if available >= outcomes.shape[1]:
        return curves
    regret = np.empty_like(curves.value)
    previous = np.zeros(outcomes.shape[0])
    for k in range(lists.shape[1]):
        best = objective.marginal_gains(outcomes, lists[:, :k])[:, :available].max(axis=1)
        regret[:, k] = np.maximum(best - (curves.value[:, k] - previous), 0.0)
        previous = curves.value[:, k]
    return dataclasses.replace(curves, regret=regret)


def offline_results(scenario: sc.Scenario, train: Dataset, test: Dataset, objective, outcomes_test,
                    fitted: list[FittedMethod], confidence: float, resamples: int, n_known: int) -> dict:
    """Predict with every fitted method on ``test`` and measure its lists, slot by slot."""
    lists = {m.name: m.predict(test) for m in fitted}
    curves = {m.name: _curves(lists[m.name], outcomes_test, objective, test.success,
                              m.available_columns(test)) for m in fitted}
    oracle_name = next(m.name for m in fitted if m.role == "oracle" and m.all_columns)
    fallback = None
    if scenario.report.fallback_action is not None:
        if scenario.report.fallback_action not in test.action_ids[test.n_library:]:
            raise scenario_error(
                scenario, ("report", "fallback_action"),
                f"unknown reference action {scenario.report.fallback_action!r}; this domain has "
                f"{list(test.action_ids[test.n_library:]) or 'none'}")
        fallback = test.action_ids.index(scenario.report.fallback_action)
    methods = {}
    for m in fitted:
        c = curves[m.name]
        summary = co.summarize(c, confidence, resamples, random_state=0)
        if c.best_cost is None:
            summary["best_cost"] = co.summarize(
                co.slot_curves(lists[m.name], test.cost, co.BestCost().prepare(train.cost)),
                confidence, resamples, random_state=0)["best_cost"]
        if fallback is not None and c.failed is not None and c.best_cost is not None:
            # where the whole list failed, run the fallback and pay what it measured
            measured = test.time_s[:, fallback] + test.cost[:, fallback]
            with_fallback = np.where(c.failed, measured[:, None], c.best_cost)
            mean, low, high = co.bootstrap_ci(with_fallback, confidence, resamples, random_state=0)
            summary["cost_with_fallback"] = {"mean": mean.tolist(), "low": low.tolist(),
                                             "high": high.tolist()}
        gap, low, high = co.paired_difference_ci(curves[oracle_name].value, c.value, confidence,
                                                 resamples, random_state=0)
        methods[m.name] = {
            "kind": m.kind,
            "role": m.role,
            "in_scenario": m.name in {s.display_name for s in scenario.methods},
            "fit_s": m.fit_s,
            **({"dagger": m.dagger} if m.dagger else {}),
            **({"selection": m.selection} if m.selection else {}),
            "predict_ms_per_query": latency_ms(m, test),
            "slots": summary,
            "gap_to_oracle": {"mean": np.atleast_1d(gap).tolist(), "low": np.atleast_1d(low).tolist(),
                              "high": np.atleast_1d(high).tolist()},
            "test_lists": lists[m.name].tolist(),
        }
        if test.secondary:
            methods[m.name]["secondary"] = executed_measures(lists[m.name], test, confidence, resamples)
        if m.role in ("learned", "baseline"):
            methods[m.name]["query_latency_ms"] = query_latency_ms(
                lists[m.name], test, methods[m.name]["predict_ms_per_query"]["median"])
        if m.n_predict > m.n_fit:
            new = lists[m.name][:, :] >= m.n_fit
            new &= lists[m.name] < test.n_library
            picks = lists[m.name][new]
            methods[m.name]["new_actions"] = {
                "share_of_slots": float(new.mean()), "lists_with_one": float(new.any(axis=1).mean()),
                "per_slot_share": new.mean(axis=0).tolist(),
                "picked": {test.action_ids[j]: int((picks == j).sum()) for j in range(m.n_fit, m.n_predict)},
                "success_when_picked": float(test.success[np.nonzero(new)[0], picks].mean()) if picks.size else None,
            }
    results = {
        "schema": RESULTS_SCHEMA,
        "scenario": {
            "name": scenario.name, "description": scenario.description, "hash": scenario.digest(),
            "path": str(scenario.source.resolve()) if scenario.source else None,
            "domain": scenario.domain.kind, "random_seed": scenario.random_seed,
            "settings": scenario.model_dump(mode="json"),
        },
        "code_version": code_version(),
        "sizes": {"train": train.n, "test": test.n, "n_actions": train.n_library - scenario.new_actions,
                  "new_actions": scenario.new_actions,
                  "n_references": len(train.action_ids) - train.n_library, "slots": scenario.slots},
        "action_ids": list(train.action_ids),
        "objective": {"kind": scenario.objective.kind, "normalizer": getattr(objective, "normalizer", None)},
        "library": {"train": library_statistics(train, n_known), "test": library_statistics(test, n_known)},
        "methods": methods,
    }
    order = {
        "library order (all actions)": np.arange(n_known),
        "success-rate order (all actions)": np.argsort(-train.library_success()[:, :n_known].mean(axis=0),
                                                       kind="stable"),
    }
    fixed = next((m.name for m in fitted if m.kind == "static_greedy"), None)
    groups = _groups(test)
    if fixed is not None:
        results["versus_fixed_list"] = versus_fixed_list(curves, fixed, groups, confidence, resamples)
        # the oracle: per environment, the cheapest library action (in every list of k >= 1)
        costs = {m.name: _best_cost(lists[m.name], test.cost) for m in fitted
                 if m.role in ("learned", "baseline")}
        oracle = np.tile(test.cost[:, :n_known].min(axis=1, keepdims=True), (1, scenario.slots))
        results["room_captured"] = room_captured(costs, fixed, oracle, confidence, resamples)
        # the same share on the training environments (in-sample): says whether a list that takes
        # little room on test environments fits its own training data (and does not carry over)
        # or does not even there (its inputs do not tell the environments apart)
        in_sample = {m.name: _best_cost(m.predict(train), train.cost) for m in fitted
                     if m.role in ("learned", "baseline") and m.available_columns(train) >= n_known}
        if fixed in in_sample:
            train_oracle = np.tile(train.cost[:, :n_known].min(axis=1, keepdims=True), (1, scenario.slots))
            results["room_captured_train"] = room_captured(in_sample, fixed, train_oracle, confidence, resamples)
    library_outcomes = (train.library_success() if outcomes_test.dtype == bool else train.library_cost())
    results["context_headroom"] = context_headroom(
        train.context(), library_outcomes[:, :n_known], test.context(),
        outcomes_test[:, :n_known], test.success[:, :n_known], objective, scenario.slots,
        confidence, resamples)
    results["anytime"] = {
        **{name: anytime(np.asarray(m["test_lists"]), test) for name, m in methods.items()
           if m["role"] not in ("oracle", "reference")},
        **{name: anytime(np.tile(o, (test.n, 1)), test) for name, o in order.items()},
    }
    return results


def _best_cost(lists: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Per environment, the smallest cost among the first k listed actions ``(n_env, K)``."""
    picked = np.take_along_axis(cost, lists, axis=1)
    return np.minimum.accumulate(picked, axis=1)


def _groups(data: Dataset) -> np.ndarray | None:
    """The environment groups a domain recorded (scene family, map), if every record has one."""
    groups = [info.get("group") for info in data.info]
    return None if any(g is None for g in groups) else np.asarray(groups, dtype=str)


def _finite(obj):
    """NaN and infinities become ``None`` so that results.json is strict JSON."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def write_results(out_dir: Path, results: Mapping) -> Path:
    """Atomically write ``results.json`` (temp file, fsync, rename)."""
    path = Path(out_dir) / "results.json"
    # compact: a paper-size rover study holds ~10^5 numbers (runs x methods x budgets)
    text = json.dumps(_finite(json.loads(json.dumps(results, default=_json_default))),
                      separators=(",", ":"), allow_nan=False)
    atomic_write_text(path, text)
    return path
