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
from toolbox import scenario as sc
from toolbox.closed_loop import ClosedLoop, run_dagger
from toolbox.dataset import Dataset
from toolbox.domain import (ClosedLoopDomain, Domain, FixedEnvironments, PolicyStatesDomain, ReportContext,
                            ReportWording, SecondaryMeasures)
from toolbox.evaluation import (EvaluationError, build_domain, collect, environment_seed,
                                evaluation_key)
from toolbox.method_specs import OracleMethod, StaticGreedyMethod
from toolbox.model import save_bundle
from toolbox.methods import FittedMethod, build_method, objective_of, uses_success
from toolbox.progress import bar
from toolbox.results import offline_results, write_results
from toolbox.store import RunLock, Store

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
                                       results["objective"]["normalizer"])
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
    """The scenario's domain, after every check that needs it and no evaluation: the library
    size, the reference actions methods and the report name, the capabilities asked for.
    Raises :class:`~toolbox.scenario.ScenarioError` (located); writes nothing."""
    try:
        domain = build_domain(scenario)
    except sc.ScenarioError:  # a file the domain reads (a problem file) located itself
        raise
    except ValueError as exc:  # a combination the schema alone cannot rule out
        raise sc.scenario_error(scenario, ("domain", *getattr(exc, "loc", ())), str(exc)) from None
    if isinstance(domain, FixedEnvironments):
        try:
            counts = {split: domain.available_environments(split) for split in ("train", "test")}
        except sc.ScenarioError:
            raise
        except ValueError as exc:
            raise sc.scenario_error(scenario, ("domain", *getattr(exc, "loc", ())), str(exc)) from None
        for split, available in counts.items():
            if available is not None and getattr(scenario, split) > available:
                raise sc.scenario_error(scenario, (split,), f"must be <= {available}: the "
                                        f"domain's {split} split has {available} environments")
    n_library = len(domain.action_ids())
    if scenario.slots > n_library - scenario.new_actions:
        raise sc.scenario_error(scenario, ("slots",),
                                f"must be <= the library size ({n_library} actions"
                                + (f", {scenario.new_actions} of them new" if scenario.new_actions else "")
                                + f"); found {scenario.slots}")
    references = list(domain.reference_ids())
    named = [(("methods", i, "action"), m.action) for i, m in enumerate(scenario.methods)
             if m.kind == "reference"]
    if scenario.report.fallback_action is not None:
        named.append((("report", "fallback_action"), scenario.report.fallback_action))
    for loc, action in named:
        if action not in references:
            close = difflib.get_close_matches(action, references, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise sc.scenario_error(scenario, loc, f"unknown reference action {action!r}{hint}; "
                                    f"this domain has {references or 'none'}")
    if scenario.evaluation.dagger_rounds and not isinstance(domain, PolicyStatesDomain):
        raise sc.scenario_error(scenario, ("evaluation", "dagger_rounds"),
                                f"the {scenario.domain.kind} domain cannot roll out a fitted "
                                "method (it has no closed loop); use 0")
    return domain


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
                raise sc.scenario_error(scenario, ("methods", i, "kind"),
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
