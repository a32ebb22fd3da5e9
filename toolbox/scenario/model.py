"""The scenario model: one frozen :class:`Scenario` per YAML file.

A scenario is one YAML file::

    name: quickstart_synthetic
    random_seed: 7
    train: 120
    test: 80
    slots: 3
    domain: {kind: synthetic, ...}      # manipulation | navigation | synthetic
    methods:
      - {kind: conseqopt_regressor, name: ConSeqOpt}
      - {kind: sort_first_slot}
    evaluation: {workers: 2}
    report: {recordings: 3}

The ``methods:`` entries and their estimators are the models of :mod:`toolbox.scenario.methods`;
:func:`load_scenario` (in :mod:`toolbox.scenario.loading`) reads a file into a frozen
:class:`Scenario` or raises :class:`ScenarioError` with one ``FILE:LINE:COL:`` line per
problem. Both modules' names stay importable from here. On the command line::

    python -m toolbox.scenario check FILE...               # as a run checks it; the resolved scenario
    python -m toolbox.scenario reference [--readme README.md]  # the field reference
"""

from __future__ import annotations

import difflib
import hashlib
import json
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import Field, PrivateAttr, model_validator

# --- domains: one of the registered domains' config models (toolbox.registry) ---------------
from toolbox import registry
from toolbox.scenario.claims import CLOSED_LOOP_METRICS, PAIRED_METRICS, PaperComparison
from toolbox.scenario.methods import (
    ConSeqOptClassifierMethod,
    ConSeqOptRegressorMethod,
    CostSensitiveSpec,
    ExtraTreesSpec,
    GradientBoostingSpec,
    Method,
    OracleMethod,
    RandomOrderMethod,
    ReferenceMethod,
    RegressionReductionSpec,
    RegressorSpec,
    RidgeSpec,
    SCPMethod,
    SlackSVMSpec,
    SortFirstSlotMethod,
    StaticGreedyMethod,
    SuccessRateMethod,
)
from toolbox.scenario.schema import StrictModel
from toolbox.workload import MAX_WORKERS, workload_problem


def _domain_union():
    return Annotated[Union[tuple(registry.config_models())], Field(discriminator="kind")]


DomainConfig = _domain_union()
# --- end of domains -------------------------------------------------------------------------

if TYPE_CHECKING:
    from toolbox.scenario.loading import load_scenario, scenario_error, scenario_errors

__all__ = [
    "BestCostObjective", "DomainConfig", "EvaluationSettings", "ObjectiveSpec", "ReportSettings",
    "Scenario", "ScenarioError", "SuccessObjective",
    # from toolbox.scenario.loading
    "load_scenario", "scenario_error", "scenario_errors",
    # from toolbox.scenario.methods
    "ConSeqOptClassifierMethod", "ConSeqOptRegressorMethod", "CostSensitiveSpec", "ExtraTreesSpec",
    "GradientBoostingSpec", "Method", "OracleMethod", "RandomOrderMethod", "ReferenceMethod",
    "RegressionReductionSpec", "RegressorSpec", "RidgeSpec", "SCPMethod", "SlackSVMSpec",
    "SortFirstSlotMethod", "StaticGreedyMethod", "SuccessRateMethod",
]


class ScenarioError(ValueError):
    """Bad scenario input: one line per problem, each ``FILE:LINE:COL: dotted.key: ...``.

    The first line is the first problem; commands print the whole message as it is.
    """

    @property
    def problems(self) -> list[str]:
        return str(self).splitlines()


# --- objective, evaluation, report ----------------------------------------------------------
class BestCostObjective(StrictModel):
    """The paper's Eq. (1): (N_o - min cost in the list) / N_o."""

    kind: Literal["best_cost"] = "best_cost"
    normalizer: float | None = Field(None, gt=0, le=1e12, description="N_o; default: largest "
                                     "training cost; at most 1e12")


class SuccessObjective(StrictModel):
    """1 if any action of the list succeeds."""

    kind: Literal["probability_of_success"] = "probability_of_success"


ObjectiveSpec = Annotated[Union[BestCostObjective, SuccessObjective], Field(discriminator="kind")]


class EvaluationSettings(StrictModel):
    """How the expensive evaluation runs (the CLI's --workers overrides ``workers``)."""

    workers: int | None = Field(None, ge=1, le=MAX_WORKERS, description="processes; default: all "
                                "cores (never more than the tasks waiting)")
    closed_loop_slots: list[Annotated[int, Field(ge=1, le=1000)]] = Field(
        default_factory=list, max_length=32, description="budgets N for a domain's closed-loop "
        "runs (e.g. the rover's [5, 10, 30]), each in [1, slots]; default: just `slots`; at most "
        "32 budgets, each a closed loop of every test run")
    dagger_rounds: int = Field(
        0, ge=0, le=20, description="DAgger-style rounds for the methods that drive a closed "
        "loop: roll the fitted method out from training start/goal pairs, evaluate the states it "
        "visits, add them to its training data and refit (domains with policy_states: the rover)")
    dagger_runs: int = Field(100, ge=1, le=100_000,
                             description="training start/goal pairs rolled out per DAgger round")
    lost_worker_timeout_s: float = Field(
        120.0, gt=0, le=86_400, description="with a Dask scheduler: seconds the run waits while "
        "no worker is connected before it stops with an error")


class ReportSettings(StrictModel):
    """What the report contains."""

    recordings: int = Field(3, ge=0, le=50, description="meshcat recordings of test episodes")
    confidence: float = Field(0.95, gt=0.5, lt=1)
    """Confidence level of the report's bootstrap confidence intervals."""
    bootstrap_resamples: int = Field(2000, ge=100, le=100_000)
    """Bootstrap resamples drawn for each confidence interval."""
    fallback_action: str | None = Field(
        None, description="a reference action run when a whole list fails (e.g. rrt_connect): "
        "adds the cost with its measured time (compute + its own cost) in place of the penalty")
    paper: PaperComparison | None = Field(
        None, description="the paper's claims beside ours (toolbox.scenario.claims): its figures as "
        "text, ours named by method, metric and k or n and read from results.json; not part of "
        "the scenario's hash")


# --- the scenario ---------------------------------------------------------------------------
class Scenario(StrictModel):
    """One run: a domain, split sizes, the methods to compare, and settings."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=80,
                      description="names the output folder reports/<name>/")
    description: str = Field("", description="free text shown at the top of the report")
    random_seed: int = Field(ge=0, le=2**32 - 1, description="every environment and learner "
                             "derives its own generator from it (SeedSequence)")
    train: int = Field(ge=1, le=1_000_000, description="training environments; (train + test) x "
                       "the domain's actions may be at most 2e7 evaluations storing at most 5e8 "
                       "numbers (toolbox.workload: what a 24 GB, 2-core machine holds)")
    test: int = Field(ge=1, le=1_000_000, description="test environments (and a domain's "
                      "closed-loop runs: test x budgets x steps at most 1e7)")
    slots: int = Field(ge=1, le=1000, description="the largest N; curves for k = 1..N")
    new_actions: int = Field(0, ge=0, le=10_000, description="the library's last K actions are hidden "
                             "from training; methods with `predict_with_new_actions` may list them")
    objective: ObjectiveSpec = Field(BestCostObjective(), description="what a list is worth")
    domain: DomainConfig = Field(description="the robot domain and its environments")
    methods: list[Method] = Field(min_length=1, max_length=64, description="methods to compare "
                                  "(the oracle is always added for the gap); at most 64, each "
                                  "fitted and tested on every environment")
    evaluation: EvaluationSettings = EvaluationSettings()
    """How the expensive evaluation runs: workers, closed-loop budgets, DAgger rounds."""
    report: ReportSettings = ReportSettings()
    """What the report contains: recordings, confidence intervals, fallback action."""

    _source: Path | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _unique_method_names(self):
        seen: dict[str, int] = {}
        for i, method in enumerate(self.methods):
            if method.display_name in seen:
                raise ValueError(
                    f"methods.{i}.name: duplicate method name {method.display_name!r} (also "
                    f"methods.{seen[method.display_name]}); give each method a distinct 'name'"
                )
            seen[method.display_name] = i
        return self

    @model_validator(mode="after")
    def _workload_within_bounds(self):
        """The products of environments, actions and stored numbers (``toolbox.workload``)."""
        if (problem := workload_problem(self)) is not None:
            raise ValueError(problem)
        return self

    @model_validator(mode="after")
    def _closed_loop_slots_within_slots(self):
        for i, n in enumerate(self.evaluation.closed_loop_slots):
            if not 1 <= n <= self.slots:
                raise ValueError(f"evaluation.closed_loop_slots.{i}: must be in [1, slots={self.slots}]; "
                                 f"found {n}")
        budgets = self.closed_loop_budgets
        for i, method in enumerate(self.methods):
            for j, n in enumerate(method.closed_loop_slots or []):
                if n not in budgets:
                    raise ValueError(f"methods.{i}.closed_loop_slots.{j}: must be one of the "
                                     f"closed-loop budgets {budgets}; found {n}")
        return self

    @model_validator(mode="after")
    def _paper_claims_name_our_quantities(self):
        if self.report.paper is None:
            return self
        names = [m.display_name for m in self.methods]
        fixed = [m.display_name for m in self.methods if m.kind == "static_greedy"]
        for i, claim in enumerate(self.report.paper.claims):
            for keys, q in claim.quantities():
                where = ".".join(["report.paper.claims", str(i), *map(str, keys)])
                if q.metric in CLOSED_LOOP_METRICS:
                    problem = self._closed_loop_quantity_problem(q, names)
                elif q.method not in names:
                    close = difflib.get_close_matches(q.method, names, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    problem = (f"method: no method {q.method!r} in this scenario{hint}; "
                               f"methods: {', '.join(names)}")
                elif q.k > self.slots:
                    problem = f"k: must be in [1, slots={self.slots}]; found {q.k}"
                else:
                    problem = None
                if problem is None and q.metric in PAIRED_METRICS + ("closed_loop_vs_fixed",) and not fixed:
                    problem = f"metric: {q.metric} needs a static_greedy method (the best fixed list)"
                if problem:
                    raise ValueError(f"{where}.{problem}")
        return self

    def _closed_loop_quantity_problem(self, q, names: list[str]) -> str | None:
        """Checks of a closed-loop quantity that need no domain (its built-in policies, such
        as the rover's green_kelly, are checked against results.json when rendering)."""
        close = difflib.get_close_matches(q.method, names, n=1, cutoff=0.8)
        if q.method not in names and close:  # a misspelt method, not a built-in policy
            return f"method: no method {q.method!r} in this scenario (did you mean {close[0]!r}?)"
        if q.n not in self.closed_loop_budgets:
            return f"n: must be one of the closed-loop budgets {self.closed_loop_budgets}; found {q.n}"
        method = next((m for m in self.methods if m.display_name == q.method), None)
        if method is not None and method.closed_loop_slots and q.n not in method.closed_loop_slots:
            return (f"n: {q.method!r} drives the closed loop only at N = "
                    f"{', '.join(map(str, method.closed_loop_slots))}; found {q.n}")
        return None

    @property
    def closed_loop_budgets(self) -> list[int]:
        """The budgets N of a domain's closed-loop runs (``slots`` unless the scenario lists some)."""
        return sorted(set(self.evaluation.closed_loop_slots) or {self.slots})

    @property
    def source(self) -> Path | None:
        """The file this scenario was loaded from."""
        return self._source

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the whole scenario, without ``report.paper`` (the
        paper's claims are commentary on a run: adding them keeps the hash of what was run)."""
        data = self.model_dump(mode="json")
        data["report"].pop("paper", None)
        return _digest(data)


def _rebuild_domain_union() -> None:
    """Make every registered domain a valid ``domain:`` section (after a registration)."""
    global DomainConfig
    DomainConfig = _domain_union()
    Scenario.model_fields["domain"].annotation = typing.get_args(DomainConfig)[0]
    Scenario.model_rebuild(force=True)


registry.on_change(_rebuild_domain_union)


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
