"""The expensive stage: every library action (and reference) evaluated on every environment.

Work travels as plain data: a scenario as JSON, a split, environment indices and action ids.
Each worker process builds its domain once (:func:`domain_for`) and reuses it. Finished
environments go into the :class:`toolbox.store.Store` as they complete, so a rerun resumes.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from toolbox import registry
from toolbox.scenario import model as sc
from toolbox.dataset import Dataset, dataset_from_records
from toolbox.domain import SPLITS, BatchedEvaluation, Domain, GroupedDomain, HasInfo, SecondaryMeasures
from toolbox.parallel import completed, window
from toolbox.progress import bar
from toolbox.store import EnvironmentRecord, Store

log = logging.getLogger("toolbox")

EVALUATION_VERSION = 1
"""Part of every evaluation key: bump when evaluation code changes what it computes."""


class EvaluationError(ValueError):
    """A domain could not build or evaluate an environment (e.g. an impossible scene distribution)."""


def build_domain(scenario: sc.Scenario) -> Domain:
    """The domain object of a scenario (heavy: builds plants, maps, ...)."""
    return registry.build_domain(scenario.domain, scenario.random_seed)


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


def evaluation_key(scenario: sc.Scenario, domain: Domain) -> str:
    """Hash of everything that determines an evaluation; learners and split sizes are not in it."""
    return sc._digest({"version": EVALUATION_VERSION, "random_seed": scenario.random_seed,
                       "domain": domain.evaluation_key()})


def environments_key(scenario: sc.Scenario, domain: Domain) -> str:
    """What a saved model must match: :func:`evaluation_key` without the version of the
    measures a domain records beside cost and success (its key's ``"measures"`` entry, if
    any), so that a change of those measures recomputes stored evaluations but leaves the
    environments, library and features a model was trained on, and the model, valid."""
    key = {k: v for k, v in domain.evaluation_key().items() if k != "measures"}
    return sc._digest({"version": EVALUATION_VERSION, "random_seed": scenario.random_seed, "domain": key})


def evaluate_environment(scenario_json: str, split: str, index: int,
                         action_ids: tuple[str, ...]) -> EnvironmentRecord:
    """The unit of parallel work: build one environment, evaluate actions, compute features."""
    t0 = time.perf_counter()
    domain = domain_for(scenario_json)
    random_seed = json.loads(scenario_json)["random_seed"]
    seed = environment_seed(random_seed, split, index)
    try:
        environment = domain.environment(split, index, seed)
        record = evaluated_record(domain, environment, split, index, action_ids)
    except ValueError as exc:  # bad input reaching a domain; bugs (other types) keep their traceback
        raise EvaluationError(f"{split} environment {index}: {exc}") from exc
    record.info["seed"] = {"entropy": random_seed, "spawn_key": list(seed.spawn_key)}
    return dataclasses.replace(record, wall_s=time.perf_counter() - t0)


def evaluate_environments(scenario_json: str, split: str, indices: list[int],
                          action_ids: tuple[str, ...]) -> list[EnvironmentRecord]:
    """Several environments in one task (a domain's batch shares work, e.g. one rover run)."""
    return [evaluate_environment(scenario_json, split, i, action_ids) for i in indices]


def evaluated_record(domain: Domain, environment, split: str, index: int,
                     action_ids: tuple[str, ...]) -> EnvironmentRecord:
    """Evaluate the actions on one environment and compute its features."""
    t0 = time.perf_counter()
    evaluations = domain.evaluate(environment, action_ids)
    t_features = time.perf_counter()
    features = domain.features(environment)
    info = dict(environment.info) if isinstance(environment, HasInfo) else {}
    if isinstance(domain, GroupedDomain):
        info["group"] = str(domain.environment_group(environment))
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


def batches(todo: list[tuple[str, int]], size: int) -> list[tuple[str, list[int]]]:
    """Consecutive indices of one split that fall in the same block of ``size``."""
    out: list[tuple[str, list[int]]] = []
    for split, i in todo:
        if (out and out[-1][0] == split and out[-1][1][-1] == i - 1
                and out[-1][1][0] // size == i // size):
            out[-1][1].append(i)
        else:
            out.append((split, [i]))
    return out


def _describe(task: tuple) -> str:
    _, _, split, indices, _ = task
    return f"{split} environments {indices}"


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
        size = max(1, int(domain.evaluation_batch)) if isinstance(domain, BatchedEvaluation) else 1
        tasks = ((evaluate_environments, scenario_json, split, indices, action_ids)
                 for split, indices in batches(todo, size))
        with bar(total=len(todo), desc="evaluating environments", unit="env", progress=progress) as shown:
            for records in completed(executor, tasks, window=window(executor), describe=_describe):
                for record in records:
                    store.put(key, record)
                    stats.evaluated += 1
                    shown.update()
    stats.wall_s = time.perf_counter() - t0
    if todo:
        log.info("evaluation: %d environments in %.1f s", stats.evaluated, stats.wall_s)
    measures = tuple(domain.secondary_measures) if isinstance(domain, SecondaryMeasures) else ()
    datasets = {
        split: dataset_from_records(
            split, [store.get(key, split, i, array_names=measures) for i in range(sizes[split])],
            action_ids, len(library), secondary=measures)
        for split in SPLITS
    }
    return datasets, stats
