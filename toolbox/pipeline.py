"""The one flow of every run, whatever its domain::

    Scenario -> registry[kind] -> domain -> environments per split
             -> evaluate(env x library) [parallel, stored]           toolbox.evaluation
             -> features -> datasets                                 toolbox.dataset
             -> fit every method on train -> predict on test          toolbox.methods
             -> closed-loop runs (domains that act), DAgger rounds    toolbox.closed_loop
             -> per-slot metrics with CIs, oracle gap, timings        toolbox.results
             -> the domain's pictures and recordings (registry entry) -> results.json

The learner never sees a robot and a domain never sees a learner: they meet here, as numpy
arrays. The domain protocol itself is in :mod:`toolbox.domain`.
"""

from __future__ import annotations

import contextlib
import difflib
import logging
import time
from datetime import datetime, timezone
from collections.abc import Mapping
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from toolbox import registry
from toolbox.scenario import model as sc
from toolbox.closed_loop import ClosedLoop, run_dagger
from toolbox.dataset import Dataset
from toolbox.domain import (ClosedLoopDomain, Domain, FixedEnvironments, PolicyStatesDomain, ReportContext,
                            ReportWording, SecondaryMeasures)
from toolbox.evaluation import (EvaluationError, build_domain, collect, environment_seed,
                                evaluation_key)
from toolbox.scenario.methods import OracleMethod, StaticGreedyMethod
from toolbox.model import save_bundle
from toolbox.methods import FittedMethod, build_method, objective_of, uses_success
from toolbox.progress import bar
from toolbox.results import offline_results, write_results
from toolbox.store import RunLock, Store
from toolbox.scenario.loading import scenario_error
from toolbox.scenario.loading import scenario_errors

__all__ = ["EvaluationError", "build_domain", "evaluate_methods", "prepare", "run"]

log = logging.getLogger("toolbox")


def run(scenario: sc.Scenario, out_dir: Path, *, workers: int | None = None,
        scheduler: str | None = None, fresh: bool = False, progress: bool | None = None,
        executor: Executor | None = None, domain: Domain | None = None) -> dict:
    """Run a scenario end to end; write ``results.json``; return the results.

    ``domain``: the scenario's domain from :func:`prepare` (built here when not given).
    """
    from toolbox.parallel import make_executor

    t_start = time.perf_counter()
    run_date = datetime.now(timezone.utc).isoformat(timespec="seconds")
    domain = prepare(scenario) if domain is None else domain
    out_dir = Path(out_dir)
    with RunLock(out_dir):  # one run writes a folder at a time; creates it
        key = evaluation_key(scenario, domain)
        with contextlib.ExitStack() as stack:
            if executor is None:
                executor = stack.enter_context(make_executor(
                    workers or scenario.evaluation.workers, scheduler,
                    lost_worker_timeout_s=scenario.evaluation.lost_worker_timeout_s))
            with Store(out_dir / "store.sqlite") as store:
                datasets, stats = collect(scenario, domain, store, key, executor, fresh, progress)
            train, test = datasets["train"], datasets["test"]
            fitted: list[FittedMethod] = []
            results = evaluate_methods(scenario, domain, train, test, executor, fitted)
        results["assets"] = _domain_assets(scenario, domain, out_dir, key, datasets, results, fitted)
        results["model"] = save_bundle(out_dir / "model", scenario, domain, fitted,
                                       results["objective"]["normalizer"], train=train, test=test)
        times = np.concatenate([train.time_s.ravel(), test.time_s.ravel()])
        results["evaluation"] = {
            "key": key, "evaluated": stats.evaluated, "reused": stats.reused, "wall_s": stats.wall_s,
            "compute_s_per_action": {"median": float(np.median(times)),
                                     "p90": float(np.percentile(times, 90)), "total": float(times.sum())},
        }
        results["run_date"] = run_date
        results["total_wall_s"] = time.perf_counter() - t_start
        write_results(out_dir, results)
    return results


def prepare(scenario: sc.Scenario) -> Domain:
    """The scenario's domain, after every check a run makes before it evaluates; writes nothing.

    The domain is built (its robot, library, scene and map files read), then checked: the split
    sizes against a domain's fixed environments, the library size against ``slots``, the
    reference actions that methods and the report name, the capabilities asked for, and the
    evaluation key (which reads the files it hashes). ``python -m toolbox.run`` and
    ``python -m toolbox.scenario check`` both call it.

    Raises :class:`~toolbox.scenario.ScenarioError`, one located line per problem, sorted by
    position. Whatever the domain raises on the way is bad input located in the scenario file
    (located by :func:`_domain_problem`)."""
    with _domain_errors(scenario):
        domain = build_domain(scenario)
    problems: list[tuple[tuple, str]] = []
    if isinstance(domain, FixedEnvironments):
        with _domain_errors(scenario):
            counts = {split: domain.available_environments(split) for split in ("train", "test")}
        for split, available in counts.items():
            if available is not None and getattr(scenario, split) > available:
                problems.append(((split,), f"must be <= {available}: the domain's {split} split "
                                 f"has {available} environments"))
    with _domain_errors(scenario):
        n_library, references = len(domain.action_ids()), list(domain.reference_ids())
    if scenario.slots > n_library - scenario.new_actions:
        problems.append((("slots",), f"must be <= the library size ({n_library} actions"
                         + (f", {scenario.new_actions} of them new" if scenario.new_actions else "")
                         + f"); found {scenario.slots}"))
    named = [(("methods", i, "action"), m.action) for i, m in enumerate(scenario.methods)
             if m.kind == "reference"]
    if scenario.report.fallback_action is not None:
        named.append((("report", "fallback_action"), scenario.report.fallback_action))
    for loc, action in named:
        if action not in references:
            close = difflib.get_close_matches(action, references, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append((loc, f"unknown reference action {action!r}{hint}; this domain has "
                             f"{references or 'none'}"))
    if scenario.evaluation.dagger_rounds and not isinstance(domain, PolicyStatesDomain):
        problems.append((("evaluation", "dagger_rounds"), f"the {scenario.domain.kind} domain cannot "
                         "roll out a fitted method (it has no closed loop); use 0"))
    if problems:
        raise scenario_errors(scenario, problems)
    with _domain_errors(scenario):
        evaluation_key(scenario, domain)
    return domain


@contextlib.contextmanager
def _domain_errors(scenario: sc.Scenario):
    """Whatever the block raises (but an interrupt) as a :class:`~toolbox.scenario.ScenarioError`
    located by :func:`_domain_problem`; one already located (a problem file's) stays as it is."""
    try:
        yield
    except sc.ScenarioError:
        raise
    except Exception as exc:  # noqa: BLE001 - a domain fails on its input in many ways
        raise scenario_errors(scenario, [_domain_problem(scenario, exc)]) from None


def _domain_problem(scenario: sc.Scenario, exc: Exception) -> tuple[tuple, str]:
    """``(loc, message)`` in the scenario of an exception its domain raised.

    A :class:`~toolbox.domain.ConfigError` names its key inside the ``domain`` section; any
    other exception is put at the domain field holding a file its message names (the longest
    such path), else at ``domain``. A ``ValueError`` says what is wrong as it is; any other
    type is named in front of its message, on one line."""
    if isinstance(exc, ValueError):
        message = str(exc)
    else:
        text = " ".join(str(exc).split())
        message = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    loc = getattr(exc, "loc", None)
    if isinstance(loc, tuple):
        return ("domain", *loc), message
    named = [(len(value), keys) for keys, value in _file_fields(scenario.domain.model_dump(mode="json"))
             if value in message]
    return ("domain", *(max(named, key=lambda n: n[0])[1] if named else ())), message


def _file_fields(value, keys: tuple = ()):
    """``(key path, text)`` of every file reference in a dumped config: an absolute path (the
    scenario's relative paths are made absolute when it loads) or a package/dataset URL."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _file_fields(item, (*keys, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _file_fields(item, (*keys, index))
    elif isinstance(value, str) and (Path(value).is_absolute() or "://" in value):
        yield keys, value


def evaluate_methods(scenario: sc.Scenario, domain: Domain, train: Dataset, test: Dataset,
                     executor: Executor | None = None, fitted: list | None = None) -> dict:
    """Fit every method on train, predict on test, and compute the per-slot metrics (and the
    closed-loop runs of a domain that acts). The fitted methods are appended to ``fitted``."""
    success = uses_success(scenario)
    objective = objective_of(scenario).prepare(train.success if success else train.cost)
    outcomes_test = test.success if success else test.cost
    specs = _with_bars(scenario, list(scenario.methods), has_references=test.n_library < len(test.action_ids))
    fitted = [] if fitted is None else fitted
    loop = None
    if isinstance(domain, ClosedLoopDomain):
        from toolbox.parallel import InProcessExecutor

        # the workers drive the built-in baselines while this process fits the methods
        executor = executor or InProcessExecutor()
        fixed = next(s.display_name for s in specs if s.kind == "static_greedy")
        loop = ClosedLoop(scenario, test.n, executor, baseline=domain.closed_loop_baseline,
                          fixed_list=fixed)
        loop.submit({}, builtins=None)
    try:
        _fit_all(scenario, specs, train, fitted, loop, executor)
        results = offline_results(scenario, train, test, objective, outcomes_test, fitted,
                                  scenario.report.confidence, scenario.report.bootstrap_resamples,
                                  train.n_library - scenario.new_actions)
        if isinstance(domain, ReportWording):
            results["report_wording"] = dict(domain.report_wording)
        if isinstance(domain, SecondaryMeasures) and test.secondary:
            results["secondary_measures"] = dict(domain.secondary_measures)
        if loop is not None:
            results["closed_loop"] = loop.collect()
            results["closed_loop_info"] = dict(domain.closed_loop_info)
            results["closed_loop_wall_s"] = loop.wall_s
            log.info("closed loop: %d runs x budgets %s in %.1f s (from the first fit on)", test.n,
                     loop.budgets, loop.wall_s)
    finally:
        if loop is not None:
            loop.cancel()
    return results


def _with_bars(scenario: sc.Scenario, specs: list, has_references: bool) -> list:
    """The scenario's methods plus the bars every report needs when the scenario lacks them:
    the best fixed list (static greedy), the oracle over everything the scene offers, and the
    oracle over the library alone when the domain has reference actions."""
    names = {s.display_name for s in specs}

    def free(name: str) -> str:
        return name if name not in names else f"{name} (added)"

    if not any(s.kind == "static_greedy" for s in specs):
        specs.append(StaticGreedyMethod(kind="static_greedy", name=free("static greedy")))
    oracles = [s for s in specs if s.role == "oracle"]
    if not any(s.actions == "all" for s in oracles):
        specs.append(OracleMethod(kind="oracle", name=free("oracle")))
    if has_references and not any(s.actions == "library" for s in oracles):
        specs.append(OracleMethod(kind="oracle", actions="library", name=free("oracle (library only)")))
    return specs


def _fit_all(scenario: sc.Scenario, specs: list, train: Dataset, fitted: list,
             loop: ClosedLoop | None, executor: Executor | None) -> None:
    waiting: list[FittedMethod] = []
    for i, spec in enumerate(bar(specs, desc="fitting methods", unit="method")):
        method = build_method(spec, i, scenario, train)
        if method.features == "F" and train.F is None:
            try:
                train.per_action()
            except ValueError as exc:
                raise scenario_error(scenario, ("methods", i, "kind"),
                                        f"{spec.kind} needs per-action features: {exc}; use "
                                        "conseqopt_classifier (context features)") from None
        fitted.append(method.fit(train))
        if method.role in ("learned", "baseline"):
            log.info("fitted %s in %.1f s", method.name, method.fit_s)
        if loop is not None and method.closes_loop:
            if scenario.evaluation.dagger_rounds:
                run_dagger(scenario, method, train, executor)
            waiting.append(method)
    if loop is not None and waiting:  # one group: each group recomputes its runs' goal fields
        loop.submit({m.name: m.policy() for m in waiting}, builtins=(),
                    method_budgets={m.name: m.closed_loop_slots for m in waiting})


def _domain_assets(scenario: sc.Scenario, domain: Domain, out_dir: Path, key: str,
                   datasets: Mapping[str, Dataset], results: Mapping,
                   fitted: list[FittedMethod]) -> list[dict]:
    """Pictures and recordings of the domain (its registry entry's ``assets``)."""
    assets_function = registry.entry(scenario.domain.kind).assets_function()
    if assets_function is None:
        return []
    learned = [m.display_name for m in scenario.methods if m.role == "learned"]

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
    assets = list(assets_function(domain, context, results))
    log.info("domain report assets: %d in %.1f s", len(assets), time.perf_counter() - t0)
    return assets
