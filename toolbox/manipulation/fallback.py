"""The complete-planner fallback, run for real: OMPL RRTConnect + path simplification in 7-D.

This is the only file that imports ``ompl``. Validity is Drake's ``SceneGraphCollisionChecker``
(environment and self collision) of the scene; the motion-validation resolution follows the
dense check's step. The planned path is judged like every other result, by the dense check.
When every seed of a list fails, the paper charges a 40 s penalty; this measures what the
fallback really costs instead: planning time plus the execution time of its result.

OMPL seeds its random numbers once per process (``planner_seed``, before the first plan), so
a rerun reproduces a fallback plan only when the process plans the same scenes in the same
order.

OMPL 2.0.1 (nanobind) notes: no ``ScopedState`` (``space.allocState()`` and ``state[i]``),
``setStateValidityChecker`` takes a plain Python callable, ``setStateValidityCheckingResolution``
is a fraction of the space's maximum extent, and ``copyFromReals`` before ``setup`` segfaults.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from toolbox.manipulation.collision import dense_check, execution_time_s
from toolbox.manipulation.config import FallbackConfig
from toolbox.manipulation.robot import SceneModel

ou.setLogLevel(ou.LogLevel.LOG_WARN)
_SEEDED = False


def _seed_once(seed: int) -> None:
    """OMPL has one process-wide seed that may be set only before the first sample."""
    global _SEEDED
    if not _SEEDED:
        ou.RNG.setSeed(seed)
        _SEEDED = True


@dataclass(frozen=True)
class FallbackResult:
    trajectory: np.ndarray  # (n, 7); just [start, goal] when no path was found
    success: bool  # dense-checked
    plan_time_s: float  # planning + simplification
    execution_time_s: float  # of the result (the penalty is the caller's business)
    status: str


def plan(
    model: SceneModel,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    config: FallbackConfig,
    check_step_rad: float,
    max_speed_rad_s: float = 1.0,
) -> FallbackResult:
    """Plan start → goal with RRTConnect, simplify, densify, dense-check."""
    t0 = time.perf_counter()
    if model.checker.CheckEdgeCollisionFree(q_start, q_goal):  # the trivial plan first
        waypoints = np.stack([q_start, q_goal])
        check = dense_check(model, waypoints, q_lower, q_upper)
        return FallbackResult(waypoints, check.success, time.perf_counter() - t0,
                              execution_time_s(waypoints, max_speed_rad_s),
                              f"direct edge; {check.status}")
    _seed_once(config.planner_seed)
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    for i in range(7):
        bounds.setLow(i, float(q_lower[i]))
        bounds.setHigh(i, float(q_upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    checker = model.checker

    def valid(state) -> bool:
        return bool(checker.CheckConfigCollisionFree(np.array([state[i] for i in range(7)])))

    setup.setStateValidityChecker(valid)
    start, goal = space.allocState(), space.allocState()
    for i in range(7):
        start[i] = float(q_start[i])
        goal[i] = float(q_goal[i])
    setup.setStartAndGoalStates(start, goal)
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(check_step_rad / space.getMaximumExtent())
    planner = og.RRTConnect(info)
    if config.range_rad is not None:
        planner.setRange(config.range_rad)
    setup.setPlanner(planner)
    setup.setup()
    solved = setup.solve(config.time_limit_s)
    if not setup.haveExactSolutionPath():
        elapsed = time.perf_counter() - t0
        return FallbackResult(np.stack([q_start, q_goal]), False, elapsed, 0.0,
                              f"rrtconnect: {solved}")
    setup.simplifySolution(config.simplify_time_s)
    path = setup.getSolutionPath()
    states = path.getStates()
    waypoints = np.array([[s[i] for i in range(7)] for s in states])
    waypoints[0], waypoints[-1] = q_start, q_goal
    elapsed = time.perf_counter() - t0
    check = dense_check(model, waypoints, q_lower, q_upper)
    return FallbackResult(waypoints, check.success, elapsed,
                          execution_time_s(waypoints, max_speed_rad_s),
                          f"rrtconnect solved, {len(waypoints)} waypoints; {check.status}")
