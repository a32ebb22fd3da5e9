"""Sampled collision checks and the paper's execution time.

Success is *not* decided here but by :func:`toolbox.manipulation.judge.certify.certify` (every edge
proven free). :func:`dense_check` samples each edge at the checker's ``edge_step_size`` with
Drake's ``SceneGraphCollisionChecker`` (environment and self collision): a quick test that can
step over a thin contact. :func:`independent_check` is the same kind of check on a separately
built plant at a fine step, for checking certified results from outside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.manipulation.robot.plant import SceneModel


@dataclass(frozen=True)
class DenseCheck:
    """Outcome of the sampled check of one trajectory."""

    collision_free: bool
    within_limits: bool
    first_bad_edge: int | None  # index of the first colliding edge found (in check order)
    time_s: float

    @property
    def success(self) -> bool:
        return self.collision_free and self.within_limits

    @property
    def status(self) -> str:
        if not self.within_limits:
            return "joint limits violated"
        if not self.collision_free:
            return f"collision on edge {self.first_bad_edge}"
        return "collision-free"


def dense_check(
    model: SceneModel,
    trajectory: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    limit_tolerance_rad: float = 1e-6,
    edge_order: np.ndarray | None = None,
) -> DenseCheck:
    """Check a (n_waypoints, 7) trajectory edge by edge with the scene's collision checker.

    ``edge_order`` only changes which edges are checked first (e.g. the least clear ones, so
    that a colliding trajectory is rejected after one or two edges); every edge is checked
    before a trajectory is called collision-free.
    """
    import time

    t0 = time.perf_counter()
    traj = np.asarray(trajectory, dtype=float)
    within = bool(
        np.all(traj >= q_lower - limit_tolerance_rad) and np.all(traj <= q_upper + limit_tolerance_rad)
    )
    checker = model.checker
    first_bad = None
    if len(traj) == 1:
        if not checker.CheckConfigCollisionFree(traj[0]):
            first_bad = 0
    order = range(len(traj) - 1) if edge_order is None else [int(i) for i in edge_order]
    if edge_order is not None and sorted(order) != list(range(len(traj) - 1)):
        raise ValueError("edge_order must be a permutation of the trajectory's edges")
    for i in order:
        if not checker.CheckEdgeCollisionFree(traj[i], traj[i + 1]):
            first_bad = i
            break
    return DenseCheck(first_bad is None, within, first_bad, time.perf_counter() - t0)


def independent_check(scene_sdf: str | None, trajectory: np.ndarray,
                      step_rad: float = 0.005, robot=None) -> int | None:
    """Check every edge of a trajectory on a freshly built plant and checker (zero padding,
    samples every ``step_rad``); returns the first colliding edge, or None when all are free."""
    from toolbox.manipulation.robot.plant import DEFAULT_ROBOT, build_scene_model

    checker = build_scene_model(scene_sdf, step_rad, robot or DEFAULT_ROBOT).checker
    traj = np.asarray(trajectory, dtype=float)
    if len(traj) == 1:
        return None if checker.CheckConfigCollisionFree(traj[0]) else 0
    for i in range(len(traj) - 1):
        if not checker.CheckEdgeCollisionFree(traj[i], traj[i + 1]):
            return i
    return None


def execution_time_s(trajectory: np.ndarray, max_speed_rad_s: float = 1.0) -> float:
    """The paper's execution time: each joint moves at most ``max_speed_rad_s``, so a segment
    takes its largest joint change divided by that speed; the trajectory takes their sum."""
    traj = np.asarray(trajectory, dtype=float)
    if len(traj) < 2:
        return 0.0
    return float(np.abs(np.diff(traj, axis=0)).max(axis=1).sum() / max_speed_rad_s)
