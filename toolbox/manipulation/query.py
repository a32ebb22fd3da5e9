"""What the manipulation domain does for a query (:class:`toolbox.domain.QueryEvaluation`).

A query is judged as in a run, with two differences that change nothing a run stores:

- its random streams (the shortcuts' draws, the fallback's seed) are keyed by the scene's
  content (:func:`content_key`: the obstacles' numbers, the start and the goal), not by its
  split and index, so the same scene gives the same path however it was built (MoveIt files,
  a scene file, a Drake diagram, an index of the training scenario);
- its evaluation carries the path the final certificate proved as ``arrays["path"]``
  (float64), which :meth:`QueryAnswers.time_path` times rest to rest between corners
  (:mod:`toolbox.manipulation.judge.timing`) and :meth:`QueryAnswers.drake_trajectory`
  returns as a Drake trajectory.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from toolbox.domain import Evaluation, TimedPath
from toolbox.manipulation.judge import timing
from toolbox.manipulation.judge.postprocess import acceleration_limits, velocity_limits
from toolbox.manipulation.seeds.library import FALLBACK


def content_key(scene) -> str:
    """A stable digest of a scene's numbers: each obstacle's kind and numeric fields (names
    and file names left out), the start and the goal, as float64 bytes."""
    digest = hashlib.sha256()
    for obstacle in scene.boxes:
        digest.update(type(obstacle).__name__.encode())
        for item in dataclasses.fields(obstacle):
            value = getattr(obstacle, item.name)
            if isinstance(value, str):
                continue
            digest.update(b"-" if value is None else np.asarray(value, dtype=np.float64).tobytes())
    for q in (scene.q_start, scene.q_goal):
        digest.update(b"|" + np.asarray(q, dtype=np.float64).tobytes())
    return f"query/{digest.hexdigest()[:32]}"


class QueryAnswers:
    """The query side of :class:`~toolbox.manipulation.domain.ManipulationDomain`."""

    def evaluate_for_query(self, environment, action_id: str, postprocess: bool = True) -> Evaluation:
        """One action for a query: the run's judgement without the raw path's TOPPRA timing
        (a report measure), keyed by the scene's content, with the certified float64 path;
        ``postprocess=False`` returns the certified optimizer output."""
        seeds = self.seeds(environment)
        known = set(seeds.ids()) | set(self.reference_ids()) | {FALLBACK}
        if action_id not in known:
            raise ValueError(f"unknown action id {action_id!r}; choose from {sorted(known)}")
        key = content_key(environment)
        if action_id == FALLBACK:
            return self.evaluate_fallback(environment, postprocess=postprocess,
                                          report_measures=False, query_key=key)
        return self.evaluate_seed(environment, seeds.by_id(action_id), postprocess=postprocess,
                                  report_measures=False, query_key=key)

    def fallback_action(self) -> str | None:
        """RRTConnect with proven edges, with the configuration's budget: the planner's own
        complete planner, whether or not a run evaluates it on every scene as a reference
        (``fallback.enabled``)."""
        return FALLBACK

    def joint_limits_rate(self, environment) -> tuple[np.ndarray, np.ndarray]:
        """The arm's joint velocity and acceleration limits (as post-processing's TOPPRA uses
        them: the plant's, the configured acceleration where the plant has none)."""
        plant = self.scene_model(environment).plant
        return (velocity_limits(plant),
                acceleration_limits(plant, self.config.postprocess.acceleration_limit_rad_s2))

    def time_path(self, environment, path: np.ndarray,
                  period_s: float = timing.SAMPLE_PERIOD_S) -> TimedPath:
        """The certified ``path`` timed rest to rest between its corners, sampled every
        ``period_s`` and at every phase boundary (every vertex among them)."""
        path = np.asarray(path, dtype=np.float64)
        found = timing.motions(path, *self.joint_limits_rate(environment))
        return TimedPath(*timing.sample(path, found, period_s))

    def drake_trajectory(self, environment, path: np.ndarray):
        """:meth:`time_path`'s trajectory as a ``pydrake.trajectories.PiecewisePolynomial``
        (cubic Hermite through the phase boundaries: the same motion exactly)."""
        from pydrake.trajectories import PiecewisePolynomial

        path = np.asarray(path, dtype=np.float64)
        found = timing.motions(path, *self.joint_limits_rate(environment))
        if not found:
            return PiecewisePolynomial(path[0].reshape(-1, 1))
        times, positions, velocities = timing.hermite_knots(found)
        return PiecewisePolynomial.CubicHermite(times, positions.T, velocities.T)
