"""What a domain is, as the pipeline sees it: plain data in, plain data out.

A domain (the 7-DOF arm on a table, the rover on a terrain map, the synthetic benchmark)
makes environments from seeds, evaluates library actions on one environment and computes
features. The learner never sees a domain and a domain never sees a learner: they meet as
numpy arrays in :mod:`toolbox.pipeline`.

Heavy objects (Drake plants, collision checkers, k-means models) stay inside the domain
object; a worker process builds its own domain once from the plain scenario
(:func:`toolbox.evaluation.domain_for`) and reuses it for every task it receives.

Every domain has the methods of :class:`Domain`. The optional capabilities are declared here
as protocols and checked with ``isinstance``: :class:`BatchedEvaluation`,
:class:`ClosedLoopDomain`, :class:`PolicyStatesDomain`, :class:`GroupedDomain`,
:class:`ReportWording`, :class:`SecondaryMeasures`, :class:`BundledFiles`,
:class:`QueriesFromFiles`, :class:`QueryEvaluation`, and environments that carry
:class:`HasInfo`. A domain's report assets and live viewer are entries of its registration
(:mod:`toolbox.registry`). :func:`toolbox.domain_check.check_domain` checks the contract.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

SPLITS = ("train", "test")


class ConfigError(ValueError):
    """Bad input that only the domain can see (a joint the robot file lacks, a problem file
    that does not parse): ``loc`` is the key path inside the scenario's ``domain`` section,
    so the run stops with one line located at that key."""

    def __init__(self, loc: tuple, message: str) -> None:
        super().__init__(message)
        self.loc = tuple(loc)


@dataclass(frozen=True)
class Evaluation:
    """Outcome of one action on one environment.

    A failed optimization or plan is data (``success=False`` and a status string), never an
    exception. ``cost`` is finite: a failure carries the domain's penalty.
    ``arrays`` holds what a report may want to replay later (a trajectory, a path); the store
    keeps them as float32 blobs.
    """

    cost: float
    success: bool
    time_s: float
    status: str
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class Features:
    """Features of one environment.

    ``X``: context features, shape ``(n_features,)``, for Algorithm 1 (classifiers).
    ``F``: per-action features, shape ``(n_actions, n_action_features)``, for Algorithm 2
    (regressors) and SCP. A domain provides at least one; the pipeline derives the other
    when a method needs it (:func:`toolbox.conseqopt.context_action_features`).
    """

    X: np.ndarray | None = None
    F: np.ndarray | None = None


Policy = Callable[[Features, int], np.ndarray]
"""A fitted method seen by a domain's closed loop: ``policy(features, n)`` -> the first ``n``
ordered action indices for one state (a list learned for N slots serves any n <= N)."""


@runtime_checkable
class Domain(Protocol):
    """The few methods every domain has (both robot domains and the synthetic one)."""

    def action_ids(self) -> list[str]:
        """Stable ids of the library's actions; their order defines the action indices."""

    def reference_ids(self) -> list[str]:
        """Extra actions evaluated beside the library (e.g. the straight-line "No Seed")."""

    def evaluation_key(self) -> Mapping[str, Any]:
        """JSON-able description of everything that determines evaluations and features.

        The evaluation store hashes it: a change here re-evaluates, a change elsewhere
        (a learner parameter) does not. An optional ``"measures"`` entry versions what is
        recorded beside cost and success only: a saved model ignores it
        (:func:`toolbox.evaluation.environments_key`).
        """

    def environment(self, split: str, index: int, seed: np.random.SeedSequence) -> Any:
        """Build environment ``index`` of ``split`` deterministically from ``seed``."""

    def evaluate(self, environment: Any, action_ids: Sequence[str]) -> list[Evaluation]:
        """Evaluate the given actions (library or reference ids) on one environment."""

    def features(self, environment: Any) -> Features:
        """Features of one environment (X and/or F)."""


@runtime_checkable
class HasInfo(Protocol):
    """An environment that carries facts for the report (family, sizes, ...), JSON-able."""

    info: Mapping[str, Any]


@runtime_checkable
class QueriesFromFiles(Protocol):
    """A domain that builds one query's environment from files (``toolbox.plan MODEL FILE...``)
    and can record what a query did."""

    def query_environment(self, files: list[str], start: Any = None, goal: Any = None) -> Any:
        """The environment of ``files``; ``ValueError`` naming the parameter for bad input."""

    def record_query(self, environment: Any, result: Any, path: str) -> Any:
        """Write a recording of ``result`` (a :class:`~toolbox.plan_result.PlanResult`) to ``path``."""


@dataclass(frozen=True)
class TimedPath:
    """A time parameterization of a query's certified path, sampled: ``times_s`` (n,),
    ``positions`` and ``velocities`` (n, joints), from rest at the path's first vertex to rest
    at its last."""

    times_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])


@runtime_checkable
class QueryEvaluation(Protocol):
    """A domain that evaluates an action for a query (:meth:`toolbox.model.Planner.plan`)
    with the same judgement as in a run, leaving out what only a report reads, and can leave
    out its post-processing when the caller does its own. A query's random streams follow
    the environment's content, not how it was built (files, a diagram, an index); its
    evaluation's ``arrays["path"]`` is the path the final certificate proved (float64)."""

    def evaluate_for_query(self, environment: Any, action_id: str, postprocess: bool = True) -> Evaluation:
        """One action's evaluation: the same judgement as :meth:`Domain.evaluate` (with
        ``postprocess``; without it, the result certified before post-processing), its random
        streams keyed by the environment's content."""

    def time_path(self, environment: Any, path: np.ndarray) -> TimedPath:
        """A time parameterization of ``path`` whose every position lies on it."""

    def fallback_action(self) -> str | None:
        """The complete planner to run when every listed action fails (None: none offered)."""


@runtime_checkable
class BundledFiles(Protocol):
    """A domain whose configuration names data files that a saved model must carry (a seed
    library learned from data): the bundle keeps a copy and its scenario names the copy."""

    def bundled_files(self) -> Mapping[tuple, str]:
        """Path of the field within the domain section (names, and indices into lists: e.g.
        ``("seeds", "library_file")``) → the file it names now."""


@runtime_checkable
class FixedEnvironments(Protocol):
    """A domain whose environments come from a fixed set (problem files), not from seeds."""

    def available_environments(self, split: str) -> int | None:
        """How many environments ``split`` has; None when any number can be drawn."""


@runtime_checkable
class GroupedDomain(Protocol):
    """A domain whose environments come in groups (scene families, maps): comparisons are
    also reported per group, with confidence intervals that resample whole groups."""

    def environment_group(self, environment: Any) -> str:
        """The group of ``environment`` (a short name)."""


@runtime_checkable
class ReportWording(Protocol):
    """How a report names a domain's cost: ``cost_label`` (e.g. "execution time") and
    ``cost_unit`` (e.g. "s")."""

    report_wording: Mapping[str, str]


@runtime_checkable
class SecondaryMeasures(Protocol):
    """Other measures of an executed action beside its cost, reported per method.

    ``secondary_measures`` maps the name of a one-element array of :attr:`Evaluation.arrays`
    to its label (e.g. ``{"toppra_s": "TOPPRA duration, post-processed (s)"}``); NaN, or no
    array, where the measure does not exist (a failure). They never change an evaluation.
    """

    secondary_measures: Mapping[str, str]


@runtime_checkable
class BatchedEvaluation(Protocol):
    """Consecutive environment indices in blocks of ``evaluation_batch`` are evaluated in one
    task (they share work in the domain, e.g. the states of one rover run)."""

    evaluation_batch: int


@runtime_checkable
class ClosedLoopDomain(Protocol):
    """A domain whose fitted methods also act, step after step, on the test split.

    ``closed_loop_baseline`` names the built-in policy every closed-loop comparison is made
    against; ``closed_loop_info`` describes the runs for a report (``baseline``, ``metric``,
    ``budget_label``, ``display_names`` of the built-in policies; optionally ``runs``, a
    sentence on what a run is, ``colours`` and ``dotted`` for the report's lines).
    """

    closed_loop_baseline: str
    closed_loop_info: Mapping[str, Any]

    def closed_loop(self, split: str, indices: list[int], policies: Mapping[str, Policy],
                    n_slots: int, *, record_paths: bool = True,
                    builtins: Sequence[str] = ()) -> dict:
        """Drive runs ``indices`` of ``split`` with each policy (and the chosen built-in
        policies) at budget ``n_slots``; JSON-able ``{"methods": [...], "runs": [...]}``
        where each run has ``"index"`` and ``"results": {method: {"traversal_cost",
        "success", ...}}``."""


@runtime_checkable
class PolicyStatesDomain(Protocol):
    """A closed-loop domain that can list the states a fitted policy visits (DAgger rounds)."""

    def policy_states(self, split: str, run_indices: Sequence[int], policy: Policy,
                      n_slots: int) -> list[Any]:
        """Environments (states) visited by ``policy`` from runs ``run_indices`` of ``split``."""


@dataclass(frozen=True)
class ReportContext:
    """What a domain may use to add pictures and recordings to a report (main process only).

    ``outcomes[split]`` holds ``cost``/``success`` arrays ``(n_env, n_actions + n_refs)`` in
    the column order of ``action_ids``; ``lists[method]`` the predicted test lists (column
    indices); ``main_method`` the scenario's first learned method. ``environment(split, i)``
    rebuilds an environment from its seed, ``arrays(split, i)`` loads the stored arrays of
    its evaluations (``{action_id: {name: array}}``). Assets go into ``out_dir``; a domain
    returns them as dicts: ``{"kind": "image" | "recording" | "html", "path": relative path
    (or "html": markup), "caption": str, "section": str, "title": str}``.
    """

    out_dir: Any
    action_ids: tuple[str, ...]
    n_library: int
    outcomes: Mapping[str, Mapping[str, np.ndarray]]
    lists: Mapping[str, np.ndarray]
    main_method: str | None
    n_recordings: int
    environment: Callable[[str, int], Any]
    arrays: Callable[[str, int], Mapping[str, Mapping[str, np.ndarray]]]
    policies: Mapping[str, Policy] = field(default_factory=dict)
    """Fitted methods that can act from features alone (for replaying closed-loop runs)."""
