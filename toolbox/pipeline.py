"""The one flow of every run, whatever its domain::

    Scenario -> environments per split -> evaluate(env x library) [parallel, stored]
             -> features -> fit every method on train -> predict on test
             -> per-slot metrics with CIs, oracle gap, timings -> results (-> report)

The learner never sees a robot and a domain never sees a learner: they meet here, as numpy
arrays. The domain protocol itself is in :mod:`toolbox.domain`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, as_completed, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, HistGradientBoostingRegressor
from sklearn.linear_model import Ridge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from tqdm import tqdm

import toolbox
from toolbox import conseqopt as co
from toolbox import scenario as sc
from toolbox.domain import SPLITS, Domain, Features, ReportContext
from toolbox.files import atomic_write_text
from toolbox.store import EnvironmentRecord, Store, as_stored

log = logging.getLogger("toolbox")

MAX_DERIVED_FEATURES = 50_000_000
"""Largest per-action feature array derived from context features (see Dataset.per_action)."""

EVALUATION_VERSION = 1
"""Part of every evaluation key: bump when evaluation code changes what it computes."""


# --- domains --------------------------------------------------------------------------------
def build_domain(scenario: sc.Scenario) -> Domain:
    """The domain object of a scenario (heavy: builds plants, maps, ...)."""
    kind = scenario.domain.kind
    if kind == "synthetic":
        from toolbox.synthetic.domain import SyntheticDomain as cls
    elif kind == "manipulation":
        from toolbox.manipulation.domain import ManipulationDomain as cls
    elif kind == "navigation":
        from toolbox.navigation.domain import NavigationDomain as cls
    else:  # the scenario schema admits no other kind
        raise ValueError(f"unknown domain kind {kind!r}")
    return cls(scenario.domain, scenario.random_seed)


_DOMAINS: dict[str, Domain] = {}


def domain_for(scenario_json: str) -> Domain:
    """The domain of a scenario given as JSON, built once per process and reused."""
    domain = _DOMAINS.get(scenario_json)
    if domain is None:
        scenario = sc.Scenario.model_validate_json(scenario_json)
        _DOMAINS.clear()  # one scenario per worker at a time keeps memory bounded
        domain = _DOMAINS[scenario_json] = build_domain(scenario)
    return domain


def environment_seed(random_seed: int, split: str, index: int) -> np.random.SeedSequence:
    """Seed of environment ``index`` of ``split``: disjoint streams for train and test."""
    return np.random.SeedSequence(entropy=random_seed, spawn_key=(SPLITS.index(split), index))


class EvaluationError(ValueError):
    """A domain could not build or evaluate an environment (e.g. an impossible scene distribution)."""


def evaluate_environment(scenario_json: str, split: str, index: int,
                         action_ids: tuple[str, ...]) -> EnvironmentRecord:
    """The unit of parallel work: build one environment, evaluate actions, compute features."""
    t0 = time.perf_counter()
    domain = domain_for(scenario_json)
    random_seed = json.loads(scenario_json)["random_seed"]
    seed = environment_seed(random_seed, split, index)
    try:
        environment = domain.environment(split, index, seed)
        record = _evaluated(domain, environment, split, index, action_ids)
    except ValueError as exc:  # bad input reaching a domain; bugs (other types) keep their traceback
        raise EvaluationError(f"{split} environment {index}: {exc}") from exc
    record.info["seed"] = {"entropy": random_seed, "spawn_key": list(seed.spawn_key)}
    return dataclasses.replace(record, wall_s=time.perf_counter() - t0)


def _evaluated(domain: Domain, environment, split: str, index: int,
               action_ids: tuple[str, ...]) -> EnvironmentRecord:
    """Evaluate the actions on one environment and compute its features."""
    t0 = time.perf_counter()
    evaluations = domain.evaluate(environment, action_ids)
    t_features = time.perf_counter()
    features = domain.features(environment)
    info = dict(getattr(environment, "info", {}) or {})
    info["features_s"] = time.perf_counter() - t_features
    return EnvironmentRecord(
        split=split, index=index, action_ids=tuple(action_ids),
        cost=np.array([e.cost for e in evaluations], dtype=float),
        success=np.array([e.success for e in evaluations], dtype=bool),
        time_s=np.array([e.time_s for e in evaluations], dtype=float),
        status=tuple(e.status for e in evaluations),
        X=None if features.X is None else np.asarray(features.X, dtype=float),
        F=None if features.F is None else np.asarray(features.F, dtype=float),
        arrays={a: dict(e.arrays) for a, e in zip(action_ids, evaluations) if e.arrays},
        info=info, wall_s=time.perf_counter() - t0,
    )


def dagger_task(scenario_json: str, run_indices: list[int], policy: "MethodPolicy", n_slots: int,
                action_ids: tuple[str, ...]) -> tuple[int, list[EnvironmentRecord]]:
    """The unit of parallel DAgger work: the training states a fitted policy visits from some
    start/goal pairs, evaluated like stored environments (features rounded to float32 as the
    store keeps them, so aggregated and stored rows agree)."""
    domain = domain_for(scenario_json)
    records = []
    for state in domain.policy_states("train", run_indices, policy, n_slots):
        record = _evaluated(domain, state, "train", -1, action_ids)
        records.append(dataclasses.replace(record, arrays={}, X=as_stored(record.X),
                                           F=as_stored(record.F)))
    return run_indices[0], records


def evaluate_environments(scenario_json: str, split: str, indices: list[int],
                          action_ids: tuple[str, ...]) -> list[EnvironmentRecord]:
    """Several environments in one task (a domain's batch shares work, e.g. one rover run)."""
    return [evaluate_environment(scenario_json, split, i, action_ids) for i in indices]


def _batches(todo: list[tuple[str, int]], size: int) -> list[tuple[str, list[int]]]:
    """Consecutive indices of one split that fall in the same block of ``size``."""
    batches: list[tuple[str, list[int]]] = []
    for split, i in todo:
        if (batches and batches[-1][0] == split and batches[-1][1][-1] == i - 1
                and batches[-1][1][0] // size == i // size):
            batches[-1][1].append(i)
        else:
            batches.append((split, [i]))
    return batches


def evaluation_key(scenario: sc.Scenario, domain: Domain) -> str:
    """Hash of everything that determines an evaluation; learners and split sizes are not in it."""
    return sc._digest({"version": EVALUATION_VERSION, "random_seed": scenario.random_seed,
                       "domain": domain.evaluation_key()})


# --- datasets -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Dataset:
    """One split as arrays; columns are the library's actions, then the references."""

    split: str
    action_ids: tuple[str, ...]
    n_library: int
    cost: np.ndarray
    success: np.ndarray
    time_s: np.ndarray
    status: tuple[tuple[str, ...], ...]
    X: np.ndarray | None
    F: np.ndarray | None
    info: tuple[dict, ...]

    @property
    def n(self) -> int:
        return self.cost.shape[0]

    def library_cost(self) -> np.ndarray:
        return self.cost[:, : self.n_library]

    def library_success(self) -> np.ndarray:
        return self.success[:, : self.n_library]

    def context(self) -> np.ndarray:
        """Context features X (flattened per-action features when the domain has no X)."""
        if self.X is not None:
            return self.X
        return self.F.reshape(self.n, -1)

    def per_action(self, n_actions: int | None = None) -> np.ndarray:
        """Per-action features F of the first ``n_actions`` library actions (default all);
        built from X when the domain has no F and the library is small."""
        n_actions = self.n_library if n_actions is None else n_actions
        if self.F is not None:
            return self.F[:, :n_actions]
        size = self.n * n_actions * n_actions * (self.X.shape[1] + 1)
        if size > MAX_DERIVED_FEATURES:
            raise ValueError(
                f"this domain gives no per-action features, and deriving them from the "
                f"{self.X.shape[1]} context features for {n_actions} actions would take "
                f"{size:.2g} numbers")
        return co.context_action_features(self.X, n_actions)

    def concat(self, other: "Dataset") -> "Dataset":
        """This split's environments followed by ``other``'s (the same columns)."""
        if other.action_ids != self.action_ids:
            raise ValueError("datasets with different actions cannot be joined")

        def join(a, b):
            return None if a is None or b is None else np.concatenate([a, b])

        return Dataset(split=self.split, action_ids=self.action_ids, n_library=self.n_library,
                       cost=join(self.cost, other.cost), success=join(self.success, other.success),
                       time_s=join(self.time_s, other.time_s), status=self.status + other.status,
                       X=join(self.X, other.X), F=join(self.F, other.F),
                       info=self.info + other.info)


def _dataset(split: str, records: list[EnvironmentRecord], action_ids: tuple[str, ...],
             n_library: int) -> Dataset:
    orders: dict[tuple[str, ...], np.ndarray | slice] = {}

    def order(rec: EnvironmentRecord) -> np.ndarray | slice:
        """Positions of ``action_ids`` in the record's own order (records mostly share one)."""
        if rec.action_ids not in orders:
            where = {a: i for i, a in enumerate(rec.action_ids)}
            positions = np.array([where[a] for a in action_ids], dtype=np.intp)
            same = len(rec.action_ids) == len(action_ids) and np.array_equal(
                positions, np.arange(len(action_ids)))
            orders[rec.action_ids] = slice(None) if same else positions
        return orders[rec.action_ids]

    def cols(rec: EnvironmentRecord, values: np.ndarray) -> np.ndarray:
        return values[order(rec)]

    def stack(name: str):
        arrays = [getattr(r, name) for r in records]
        return None if any(a is None for a in arrays) else np.stack(arrays)

    F = stack("F")
    return Dataset(
        split=split, action_ids=action_ids, n_library=n_library,
        cost=np.stack([cols(r, r.cost) for r in records]),
        success=np.stack([cols(r, r.success) for r in records]),
        time_s=np.stack([cols(r, r.time_s) for r in records]),
        status=tuple(tuple(np.asarray(r.status, dtype=object)[order(r)]) for r in records),
        X=stack("X"), F=None if F is None else F[:, :n_library],
        info=tuple(dict(r.info) for r in records),
    )


@dataclass
class EvaluationStats:
    evaluated: int = 0
    reused: int = 0
    wall_s: float = 0.0


def collect(scenario: sc.Scenario, domain: Domain, store: Store, key: str, executor: Executor,
            fresh: bool = False, progress: bool | None = None) -> tuple[dict[str, Dataset], EvaluationStats]:
    """Evaluate every missing environment of every split (in parallel) and load all from the store."""
    library = tuple(domain.action_ids())
    action_ids = library + tuple(domain.reference_ids())
    scenario_json = scenario.model_dump_json()
    sizes = {"train": scenario.train, "test": scenario.test}
    stats = EvaluationStats()
    todo: list[tuple[str, int]] = []
    for split in SPLITS:
        have = set() if fresh else store.have(key, split, action_ids)
        missing = [i for i in range(sizes[split]) if i not in have]
        stats.reused += sizes[split] - len(missing)
        todo.extend((split, i) for i in missing)
    log.info("evaluation: %d environments to evaluate, %d reused from %s", len(todo), stats.reused,
             store.path)
    t0 = time.perf_counter()
    if todo:
        size = max(1, int(getattr(domain, "evaluation_batch", 1)))
        tasks = ((evaluate_environments, scenario_json, split, indices, action_ids)
                 for split, indices in _batches(todo, size))
        with tqdm(total=len(todo), desc="evaluating environments", unit="env",
                  disable=_quiet(progress)) as bar:
            for records in _completed(executor, tasks, window=_window(executor)):
                for record in records:
                    store.put(key, record)
                    stats.evaluated += 1
                    bar.update()
    stats.wall_s = time.perf_counter() - t0
    if todo:
        log.info("evaluation: %d environments in %.1f s", stats.evaluated, stats.wall_s)
    datasets = {
        split: _dataset(split, [store.get(key, split, i) for i in range(sizes[split])],
                        action_ids, len(library))
        for split in SPLITS
    }
    return datasets, stats


def _window(executor: Executor) -> int:
    """Tasks kept in flight: enough to keep every worker busy, few enough to store as we go."""
    workers = getattr(executor, "_max_workers", None)
    if workers is None:  # Dask: as many as its workers have threads, or a generous default
        client = getattr(executor, "_client", None)
        try:
            workers = sum(w["nthreads"] for w in client.scheduler_info()["workers"].values())
        except Exception:  # noqa: BLE001 - any failure to ask just means the default
            workers = 16
    return 1 if workers == 1 else 2 * int(workers)


def _completed(executor: Executor, tasks, window: int):
    """Results of ``tasks`` (tuples ``(fn, *args)``) as they complete, at most ``window`` in flight.

    An in-process executor runs each task at submission; with ``window=1`` each result is
    handed back (and stored) before the next task starts.
    """
    pending = set()
    try:
        for fn, *args in tasks:
            pending.add(executor.submit(fn, *args))
            if len(pending) >= window:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield future.result()
    finally:
        for future in pending:
            future.cancel()


def _quiet(progress: bool | None) -> bool:
    return not sys.stderr.isatty() if progress is None else not progress


# --- methods --------------------------------------------------------------------------------
def _regressor(spec):
    if spec.kind == "ridge":
        return make_pipeline(StandardScaler(), Ridge(alpha=spec.alpha))
    if spec.kind == "extra_trees":
        return ExtraTreesRegressor(n_estimators=spec.n_estimators, min_samples_leaf=spec.min_samples_leaf,
                                   max_features=spec.max_features, n_jobs=1)
    if spec.kind == "gradient_boosting":
        return HistGradientBoostingRegressor(max_iter=spec.max_iter, learning_rate=spec.learning_rate,
                                             max_leaf_nodes=spec.max_leaf_nodes)
    raise ValueError(f"unknown regressor kind {spec.kind!r}")


def _cost_sensitive(spec):
    if spec.kind == "regression":
        return co.CostSensitiveRegression(_regressor(spec.regressor))
    if spec.kind == "slack_svm":
        return co.OnlineSlackRescalingSVM(alpha=spec.alpha, n_epochs=spec.n_epochs, eta0=spec.eta0)
    raise ValueError(f"unknown cost-sensitive learner kind {spec.kind!r}")


def objective_of(scenario: sc.Scenario) -> co.Objective:
    spec = scenario.objective
    if spec.kind == "best_cost":
        return co.BestCost(normalizer=spec.normalizer)
    return co.ProbabilityOfSuccess()


@dataclass
class FittedMethod:
    """A method of the scenario, fitted, with what it needs at prediction time."""

    name: str
    kind: str
    estimator: object
    features: str  # "X" | "F" | "none"
    success_outcomes: bool = False  # learn from success flags (ProbabilityOfSuccess), else costs
    reference: int | None = None  # column of a reference action
    n_fit: int = 0  # library actions seen in training (the first n_fit)
    n_predict: int = 0  # library actions it may list at test time (more: new actions, no retraining)
    fit_s: float = 0.0
    dagger: list = dataclasses.field(default_factory=list)  # one entry per DAgger round
    closed_loop_slots: list[int] | None = None  # budgets it drives a closed loop at (None: all)

    def outcomes(self, data: Dataset) -> np.ndarray:
        matrix = data.library_success() if self.success_outcomes else data.library_cost()
        return matrix[:, : self.n_fit]

    def predict(self, data: Dataset, rows: slice | np.ndarray | None = None) -> np.ndarray:
        rows = slice(None) if rows is None else rows
        if self.reference is not None:
            n = len(np.arange(data.n)[rows])
            return np.full((n, self.estimator), self.reference, dtype=np.intp)
        if self.kind == "oracle":
            outcomes = self.outcomes(data)[rows]
            return self.estimator.predict(outcomes, outcomes)
        return self.estimator.predict(self._features(data, predicting=True)[rows])

    def _features(self, data: Dataset, predicting: bool = False) -> np.ndarray:
        if self.features == "X":
            return data.context()
        return data.per_action(self.n_predict if predicting else self.n_fit)

    @property
    def closes_loop(self) -> bool:
        """Whether the method drives a domain's closed loop (the oracle and random order are
        the domain's own built-in baselines there; a reference action is not a policy)."""
        return self.kind not in ("oracle", "random_order") and self.reference is None

    def policy(self) -> "MethodPolicy":
        """Closed-loop view for a domain: features of one state -> ordered action indices."""
        if self.kind == "oracle" or self.reference is not None:
            raise ValueError(f"method {self.name!r} cannot run closed loop from features alone")
        return MethodPolicy(self.estimator, self.features, self.n_predict)


@dataclass(frozen=True)
class MethodPolicy:
    """A fitted method as a :data:`toolbox.domain.Policy` (picklable: it travels to workers)."""

    estimator: object
    features: str
    n_predict: int

    def __call__(self, features: Features, n_slots: int | None = None) -> np.ndarray:
        """The first ``n_slots`` (default all) actions of the method's list for one state."""
        if self.features == "X":
            x = features.X if features.X is not None else np.ravel(features.F)
            return self.estimator.predict(np.asarray(x, dtype=float)[None], n_slots=n_slots)[0]
        F = None if features.F is None else np.asarray(features.F)[: self.n_predict]
        if F is None:
            F = co.context_action_features(np.asarray(features.X)[None], self.n_predict)[0]
        return self.estimator.predict(np.asarray(F, dtype=float)[None], n_slots=n_slots)[0]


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


RECORDED_RUNS = 16
"""Closed-loop runs whose driven paths are kept in results.json (for pictures and replays)."""


def build_method(spec, index: int, scenario: sc.Scenario, data: Dataset) -> FittedMethod:
    """An unfitted method from its scenario entry."""
    n = scenario.slots
    objective = objective_of(scenario)
    random_state = int(np.random.SeedSequence(entropy=scenario.random_seed,
                                              spawn_key=(len(SPLITS), index)).generate_state(1)[0])
    kind = spec.kind
    if kind == "conseqopt_classifier":
        est, feats = co.ConSeqOptClassifier(_cost_sensitive(spec.estimator), n_slots=n,
                                            objective=objective, random_state=random_state), "X"
    elif kind == "conseqopt_regressor":
        est, feats = co.ConSeqOptRegressor(_regressor(spec.estimator), n_slots=n, objective=objective,
                                           difference=spec.difference, aggregate=spec.aggregate,
                                           max_train_actions=spec.max_train_actions,
                                           random_state=random_state), "F"
    elif kind == "scp":
        est, feats = co.SCP(_regressor(spec.estimator), n_slots=n, objective=objective,
                            n_rounds=spec.n_rounds, max_train_actions=spec.max_train_actions,
                            random_state=random_state), "F"
    elif kind == "sort_first_slot":
        est, feats = co.SortFirstSlot(_regressor(spec.estimator), n_slots=n, objective=objective,
                                      random_state=random_state), "F"
    elif kind == "static_greedy":
        est, feats = co.StaticGreedy(n_slots=n, objective=objective), "X"
    elif kind == "success_rate":
        est, feats = co.SuccessRateOrder(n_slots=n, objective=objective), "X"
    elif kind == "random_order":
        est, feats = co.RandomOrder(n_slots=n, random_state=random_state), "X"
    elif kind == "oracle":
        est, feats = co.Oracle(n_slots=n, objective=objective), "X"
    elif kind == "reference":
        if spec.action not in data.action_ids[data.n_library:]:
            raise sc.scenario_error(
                scenario, ("methods", index, "action"),
                f"unknown reference action {spec.action!r}; this domain has "
                f"{list(data.action_ids[data.n_library:]) or 'none'}")
        return FittedMethod(spec.display_name, kind, n, "none",
                            reference=data.action_ids.index(spec.action))
    else:  # the scenario schema admits no other kind
        raise ValueError(f"unknown method kind {kind!r}")
    n_fit = data.n_library - scenario.new_actions
    n_predict = data.n_library if getattr(spec, "predict_with_new_actions", False) else n_fit
    return FittedMethod(spec.display_name, kind, est, feats,
                        success_outcomes=scenario.objective.kind == "probability_of_success",
                        n_fit=n_fit, n_predict=n_predict, closed_loop_slots=spec.closed_loop_slots)


def fit_method(method: FittedMethod, data: Dataset) -> FittedMethod:
    if method.reference is not None:
        return method
    t0 = time.perf_counter()
    method.estimator.fit(method._features(data), method.outcomes(data))
    method.fit_s = time.perf_counter() - t0
    return method


# --- the run --------------------------------------------------------------------------------
def _latency_ms(method: FittedMethod, data: Dataset, max_queries: int = 100) -> dict[str, float]:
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
    measured compute seconds they took (the stored evaluation times), and the failures.
    """
    rows = np.arange(data.n)[:, None]
    success = data.success[rows, lists]
    times = data.time_s[rows, lists]
    first = np.where(success.any(axis=1), success.argmax(axis=1), lists.shape[1])
    out = {"actions_per_query": [], "compute_s_per_query": [], "failures": []}
    for k in range(1, lists.shape[1] + 1):
        used = np.minimum(first + 1, k)
        mask = np.arange(lists.shape[1])[None, :] < used[:, None]
        out["actions_per_query"].append(float(used.mean()))
        out["compute_s_per_query"].append(float((times * mask).sum(axis=1).mean()))
        out["failures"].append(int((first >= k).sum()))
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


def run(scenario: sc.Scenario, out_dir: Path, *, workers: int | None = None,
        scheduler: str | None = None, fresh: bool = False, progress: bool | None = None,
        executor: Executor | None = None) -> dict:
    """Run a scenario end to end; write ``results.json``; return the results."""
    from toolbox.parallel import make_executor

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    try:
        domain = build_domain(scenario)
    except ValueError as exc:  # a combination the schema alone cannot rule out
        raise sc.scenario_error(scenario, ("domain",), str(exc)) from None
    n_library = len(domain.action_ids())
    if scenario.slots > n_library - scenario.new_actions:
        raise sc.scenario_error(scenario, ("slots",),
                                f"must be <= the library size ({n_library} actions"
                                + (f", {scenario.new_actions} of them new" if scenario.new_actions else "")
                                + f"); found {scenario.slots}")
    if scenario.evaluation.dagger_rounds and not callable(getattr(domain, "policy_states", None)):
        raise sc.scenario_error(scenario, ("evaluation", "dagger_rounds"),
                                f"the {scenario.domain.kind} domain cannot roll out a fitted "
                                "method (it has no closed loop); use 0")
    key = evaluation_key(scenario, domain)
    with contextlib.ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(make_executor(workers or scenario.evaluation.workers, scheduler))
        with Store(out_dir / "store.sqlite") as store:
            datasets, stats = collect(scenario, domain, store, key, executor, fresh, progress)
        train, test = datasets["train"], datasets["test"]
        fitted: list[FittedMethod] = []
        results = evaluate_methods(scenario, domain, train, test, executor, fitted)
    results["assets"] = _domain_assets(scenario, domain, out_dir, key, datasets, results, fitted)
    results["evaluation"] = {
        "key": key, "evaluated": stats.evaluated, "reused": stats.reused,
        "wall_s": stats.wall_s,
        "compute_s_per_action": {
            "median": float(np.median(np.concatenate([train.time_s.ravel(), test.time_s.ravel()]))),
            "p90": float(np.percentile(np.concatenate([train.time_s.ravel(), test.time_s.ravel()]), 90)),
            "total": float(train.time_s.sum() + test.time_s.sum()),
        },
    }
    results["total_wall_s"] = time.perf_counter() - t_start
    write_results(out_dir, results)
    return results


def evaluate_methods(scenario: sc.Scenario, domain: Domain, train: Dataset, test: Dataset,
                     executor: Executor | None = None, fitted: list | None = None) -> dict:
    """Fit every method on train, predict on test, and compute the per-slot metrics.

    The fitted methods are appended to ``fitted`` when given.
    """
    objective = objective_of(scenario).prepare(
        train.success if scenario.objective.kind == "probability_of_success" else train.cost)
    outcomes_test = test.success if scenario.objective.kind == "probability_of_success" else test.cost
    confidence = scenario.report.confidence
    resamples = scenario.report.bootstrap_resamples
    n_known = train.n_library - scenario.new_actions
    specs = list(scenario.methods)
    if not any(s.kind == "oracle" for s in specs):
        specs.append(sc.OracleMethod(kind="oracle", name="oracle"))
    fitted = [] if fitted is None else fitted
    loop = None
    if callable(getattr(domain, "closed_loop", None)):
        from toolbox.parallel import InProcessExecutor

        # the workers drive the built-in baselines while this process fits the methods
        executor = executor or InProcessExecutor()
        loop = ClosedLoop(scenario, test.n, executor)
        loop.submit({}, builtins=None)
    try:
        _fit_all(scenario, specs, train, fitted, loop, executor)
        results = _offline_results(scenario, train, test, objective, outcomes_test, specs, fitted,
                                   confidence, resamples, n_known)
        if loop is not None:
            results["closed_loop"] = loop.collect()
            results["closed_loop_wall_s"] = loop.wall_s
            log.info("closed loop: %d runs x budgets %s in %.1f s (from the first fit on)", test.n,
                     loop.budgets, loop.wall_s)
    finally:
        if loop is not None:
            loop.cancel()
    return results


def _fit_all(scenario: sc.Scenario, specs: list, train: Dataset, fitted: list,
             loop: "ClosedLoop | None", executor: Executor | None) -> None:
    waiting: list[FittedMethod] = []
    for i, spec in enumerate(tqdm(specs, desc="fitting methods", unit="method", disable=_quiet(None))):
        method = build_method(spec, i, scenario, train)
        if method.features == "F" and train.F is None:
            try:
                train.per_action()
            except ValueError as exc:
                raise sc.scenario_error(scenario, ("methods", i, "kind"),
                                        f"{spec.kind} needs per-action features: {exc}; use "
                                        "conseqopt_classifier (context features)") from None
        fitted.append(fit_method(method, train))
        if method.reference is None and method.kind != "oracle":
            log.info("fitted %s in %.1f s", method.name, method.fit_s)
        if loop is not None and method.closes_loop:
            if scenario.evaluation.dagger_rounds:
                _dagger(scenario, method, train, executor)
            waiting.append(method)
    if loop is not None and waiting:  # one group: each group recomputes its runs' goal fields
        loop.submit({m.name: m.policy() for m in waiting}, builtins=(),
                    method_budgets={m.name: m.closed_loop_slots for m in waiting})


def _dagger(scenario: sc.Scenario, method: FittedMethod, train: Dataset, executor: Executor) -> None:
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
        parts = sorted(_completed(executor, tasks, _window(executor)), key=lambda part: part[0])
        records = [record for _, part in parts for record in part]
        added = _dataset("train", records, data.action_ids, data.n_library)
        rollout_s = time.perf_counter() - t0
        data = data.concat(added)
        fit_method(method, data)
        method.dagger.append({"round": round_, "states_added": added.n, "training_states": data.n,
                              "rollout_s": rollout_s, "fit_s": method.fit_s})
        log.info("DAgger round %d of %s: %d states visited, refitted on %d in %.1f s", round_,
                 method.name, added.n, data.n, method.fit_s)


def _offline_results(scenario: sc.Scenario, train: Dataset, test: Dataset, objective, outcomes_test,
                     specs: list, fitted: list, confidence: float, resamples: int, n_known: int) -> dict:
    lists = {m.name: m.predict(test) for m in fitted}
    curves = {name: co.slot_curves(l, outcomes_test, objective, test.success) for name, l in lists.items()}
    oracle_name = next(m.name for m in fitted if m.kind == "oracle")
    fallback = None
    if scenario.report.fallback_action is not None:
        if scenario.report.fallback_action not in test.action_ids[test.n_library:]:
            raise sc.scenario_error(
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
            "in_scenario": m.name in {s.display_name for s in scenario.methods},
            "fit_s": m.fit_s,
            **({"dagger": m.dagger} if m.dagger else {}),
            "predict_ms_per_query": _latency_ms(m, test),
            "slots": summary,
            "gap_to_oracle": {"mean": np.atleast_1d(gap).tolist(), "low": np.atleast_1d(low).tolist(),
                              "high": np.atleast_1d(high).tolist()},
            "test_lists": lists[m.name].tolist(),
        }
        if m.kind != "oracle" and m.reference is None:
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
        "schema": 1,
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
    results["anytime"] = {
        **{name: anytime(np.asarray(m["test_lists"]), test) for name, m in methods.items()
           if m["kind"] not in ("oracle", "reference")},
        **{name: anytime(np.tile(o, (test.n, 1)), test) for name, o in order.items()},
    }
    return results


class ClosedLoop:
    """Every closed-loop run of the test split, every budget, submitted in groups of methods.

    Each :meth:`submit` queues chunks of runs for a group of methods on the executor: the
    built-in baselines need no fitting, so they start first and run while the main process
    fits; the fitted methods follow as one group (each group recomputes its runs' start/goal
    pairs and goal fields). :meth:`collect` waits for all of them and merges the runs. A run's
    result for one method does not depend on which other methods share its task, so the
    grouping changes no number.
    """

    def __init__(self, scenario: sc.Scenario, n_runs: int, executor: Executor):
        self.scenario, self.n_runs, self.executor = scenario, n_runs, executor
        self.budgets = scenario.closed_loop_budgets
        chunk = max(1, min(RECORDED_RUNS, -(-n_runs // max(1, 2 * _window(executor)))))
        self.chunks = [list(range(i, min(i + chunk, n_runs))) for i in range(0, n_runs, chunk)]
        self._scenario_json = scenario.model_dump_json()
        self._futures: list = []
        self._names: list[str] = []
        self._start = time.perf_counter()
        self.wall_s = 0.0

    def submit(self, policies: Mapping[str, MethodPolicy], builtins: tuple[str, ...] | None,
               method_budgets: Mapping[str, list[int] | None] | None = None) -> None:
        self._names += list(policies)
        for c in self.chunks:
            self._futures.append(self.executor.submit(
                closed_loop_task, self._scenario_json, "test", c, dict(policies), self.budgets,
                c[0] < RECORDED_RUNS, builtins, method_budgets))

    def cancel(self) -> None:
        for future in self._futures:
            future.cancel()

    def collect(self) -> dict[str, dict]:
        runs: dict[int, dict[int, dict]] = {n: {} for n in self.budgets}
        header: dict[int, dict] = {}
        methods: dict[int, list[str]] = {n: [] for n in self.budgets}
        total = self.n_runs * len(self._futures) // max(1, len(self.chunks))  # runs x method groups
        with tqdm(total=total, desc="closed-loop runs", unit="run", disable=_quiet(None)) as bar:
            for future in as_completed(self._futures):
                part = future.result()
                for n, chunk in part.items():
                    header.setdefault(n, {k: v for k, v in chunk.items() if k not in ("runs", "methods")})
                    methods[n] += [m for m in chunk["methods"] if m not in methods[n]]
                    for record in chunk["runs"]:
                        mine = runs[n].setdefault(record["index"], {**record, "results": {}})
                        mine["results"].update(record["results"])
                bar.update(len(next(iter(part.values()))["runs"]) if part else 0)
        self.wall_s = time.perf_counter() - self._start
        confidence, resamples = self.scenario.report.confidence, self.scenario.report.bootstrap_resamples
        out = {}
        for n in self.budgets:
            # policies in the order they were fitted, then the domain's built-in baselines
            order = [m for m in self._names if m in methods[n]] + [m for m in methods[n] if m not in self._names]
            merged = {**header[n], "methods": order,
                      "runs": [_ordered_results(runs[n][i], order) for i in sorted(runs[n])]}
            merged["summary"] = summarize_closed_loop(merged, confidence, resamples)
            out[str(n)] = merged
        return out


def _ordered_results(record: dict, order: list[str]) -> dict:
    return {**record, "results": {m: record["results"][m] for m in order}}


def _ratio_ci(a: np.ndarray, b: np.ndarray, confidence: float, resamples: int) -> dict:
    """(mean(a) - mean(b)) / mean(b) in percent, with a paired bootstrap CI over runs."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), size=(resamples, len(a)))
    boot = 100 * (a[idx].mean(axis=1) - b[idx].mean(axis=1)) / b[idx].mean(axis=1)
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(boot, [tail, 100 - tail])
    return {"percent": float(100 * (a.mean() - b.mean()) / b.mean()), "low": float(low),
            "high": float(high)}


def summarize_closed_loop(runs: Mapping, confidence: float = 0.95, resamples: int = 2000,
                          baseline: str = "green_kelly") -> dict:
    """Per method over the same runs: mean traversal cost (all runs, failures charged their
    penalty; and over the runs every method finished), success rate, and the paired
    percentage difference against ``baseline`` with a bootstrap CI."""
    methods = list(runs["methods"])
    cost = {m: np.array([r["results"][m]["traversal_cost"] for r in runs["runs"]]) for m in methods}
    ok = {m: np.array([r["results"][m]["success"] for r in runs["runs"]], dtype=bool) for m in methods}
    all_ok = np.logical_and.reduce([ok[m] for m in methods]) if methods else np.zeros(0, bool)
    out = {"runs": len(runs["runs"]), "finished_by_all": int(all_ok.sum()), "baseline": baseline,
           "methods": {}}
    for m in methods:
        mean, low, high = co.bootstrap_ci(cost[m], confidence, resamples, random_state=0)
        entry = {"mean_cost": float(mean), "low": float(low), "high": float(high),
                 "success_rate": float(ok[m].mean()),
                 "mean_cost_finished_by_all": float(cost[m][all_ok].mean()) if all_ok.any() else None}
        if baseline in cost and len(cost[m]):
            entry["vs_baseline"] = _ratio_ci(cost[m], cost[baseline], confidence, resamples)
            if all_ok.sum() > 1:
                entry["vs_baseline_finished_by_all"] = _ratio_ci(cost[m][all_ok], cost[baseline][all_ok],
                                                                 confidence, resamples)
        out["methods"][m] = entry
    return out


def _domain_assets(scenario: sc.Scenario, domain: Domain, out_dir: Path, key: str,
                   datasets: Mapping[str, Dataset], results: Mapping,
                   fitted: list[FittedMethod]) -> list[dict]:
    """Pictures and recordings of the domain (:func:`toolbox.report.assets.domain_assets`)."""
    from toolbox.report.assets import domain_assets

    learned = [m.display_name for m in scenario.methods
               if m.kind in ("conseqopt_regressor", "conseqopt_classifier", "scp")]

    def arrays(split: str, index: int):
        with Store(out_dir / "store.sqlite") as store:
            return store.get(key, split, index, with_arrays=True).arrays

    test = datasets["test"]
    context = ReportContext(
        out_dir=out_dir, action_ids=test.action_ids, n_library=test.n_library,
        outcomes={s: {"cost": d.cost, "success": d.success} for s, d in datasets.items()},
        lists={name: np.asarray(m["test_lists"]) for name, m in results["methods"].items()},
        main_method=learned[0] if learned else None, n_recordings=scenario.report.recordings,
        environment=lambda split, i: domain.environment(
            split, i, environment_seed(scenario.random_seed, split, i)),
        arrays=arrays,
        policies={m.name: m.policy() for m in fitted if m.closes_loop},
    )
    t0 = time.perf_counter()
    assets = domain_assets(scenario.domain.kind, domain, context, results)
    log.info("domain report assets: %d in %.1f s", len(assets), time.perf_counter() - t0)
    return assets


def code_version() -> dict:
    version = {"toolbox": toolbox.__version__, "git": None}
    try:
        root = Path(toolbox.__file__).resolve().parents[1]
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=5)
        if out.returncode == 0:
            version["git"] = out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return version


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
