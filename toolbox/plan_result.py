"""What :meth:`toolbox.model.Planner.plan` returns for one query (:class:`PlanResult`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from toolbox.domain import Evaluation, TimedPath


@dataclass(frozen=True)
class PlanResult:
    """What :meth:`Planner.plan` did for one query.

    ``actions``: the listed actions in order; ``tried``: those evaluated, in order (the
    fallback last when it ran), with their ``costs`` (a failure's is the domain's penalty)
    and whether each ``succeeded``;
    ``mode``: ``"first"`` (stopped at the first success) or ``"best"`` (every listed action
    tried, the cheapest success kept); ``success`` and ``action``: whether and which one
    answered; ``fallback``: whether the domain's complete planner answered; ``evaluation``:
    the answer's :class:`~toolbox.domain.Evaluation`, or the last failure's. For a domain with
    :class:`~toolbox.domain.QueryEvaluation`: ``path``, the path the final certificate proved
    (float64), and ``times_s``, ``positions``, ``velocities``, ``duration_s``, a time
    parameterization of that path (every position lies on it). ``timings``: ``features_s``,
    ``predict_s``, ``evaluate_s``, ``total_s``.
    """

    actions: list[str]
    tried: list[str]
    success: bool
    action: str | None
    evaluation: Evaluation | None
    timings: dict[str, float] = field(default_factory=dict)
    mode: str = "first"
    costs: list[float] = field(default_factory=list)
    succeeded: list[bool] = field(default_factory=list)
    fallback: bool = False
    path: np.ndarray | None = None
    timed: TimedPath | None = None

    @property
    def trajectory(self) -> np.ndarray | None:
        """The certified path when there is one, else the evaluation's stored waypoints."""
        if self.path is not None:
            return self.path
        arrays = {} if self.evaluation is None else self.evaluation.arrays
        return arrays.get("trajectory")

    @property
    def times_s(self) -> np.ndarray | None:
        return None if self.timed is None else self.timed.times_s

    @property
    def positions(self) -> np.ndarray | None:
        return None if self.timed is None else self.timed.positions

    @property
    def velocities(self) -> np.ndarray | None:
        return None if self.timed is None else self.timed.velocities

    @property
    def duration_s(self) -> float | None:
        return None if self.timed is None else self.timed.duration_s


PLAN_MODES = ("first", "best")
