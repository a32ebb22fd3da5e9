"""The complete-planner fallback, run for real: OMPL RRTConnect in the planned joints' space, with proven edges.

This is the only file that imports ``ompl``. A state is valid when Drake's
``SceneGraphCollisionChecker`` finds it free (environment and self collision); a motion is
valid only when :meth:`~toolbox.manipulation.judge.certify.Certifier.prove_edge` proves it free, so
the planner cannot step over a thin contact the way a sampled motion check can. OMPL's own
simplifier is not used: the found path goes through the shared post-processing
(:mod:`toolbox.manipulation.judge.postprocess`) and the final :func:`~toolbox.manipulation.judge.certify.certify`,
like every other planner's result. When every seed of a list fails, the paper charges a 40 s
penalty; this measures what the fallback really costs instead.

Deterministic: OMPL draws every planner's and sampler's seed from one process-wide seed
generator, which ``RNG.setSeed`` re-seeds (OMPL logs an error about it after the first plan,
silenced here); seeding it from the environment right before each plan makes the plan depend
on the environment only, not on what the process planned before. The planner stops on a
budget of collision queries (state checks plus edge-proof queries), counted in Python and
handed to OMPL as a ``PlannerTerminationCondition``; the wall-clock limit is a safety net
that names itself in the status when it fires.

OMPL 2.0.1 (nanobind) notes: no ``ScopedState`` (``space.allocState()`` and ``state[i]``),
``setStateValidityChecker`` takes a plain Python callable, ``ob.MotionValidator`` can be
subclassed in Python, ``copyFromReals`` before ``setup`` segfaults.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from toolbox.manipulation.judge.certify import Certifier
from toolbox.manipulation.optimize.config import FallbackConfig

ou.setLogLevel(ou.LogLevel.LOG_WARN)


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator (planners and samplers made afterwards follow it)."""
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # "random number generation already started"
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)


@dataclass(frozen=True)
class FallbackResult:
    trajectory: np.ndarray  # (n, joints); just [start, goal] when no path was found
    success: bool  # every edge proven (the final certificate is the caller's)
    plan_time_s: float
    status: str
    queries: int  # collision queries spent (state checks + edge-proof queries)


class _ProvenMotion(ob.MotionValidator):
    """OMPL motion check = an edge proof; counts the queries it spends."""

    def __init__(self, info, certifier: Certifier, counter: dict, edge_queries: int, n_joints: int) -> None:
        super().__init__(info)
        self._certifier, self._counter, self._edge_queries = certifier, counter, edge_queries
        self._n = n_joints

    def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802 (OMPL's name)
        qa = np.array([s1[i] for i in range(self._n)])
        qb = np.array([s2[i] for i in range(self._n)])
        proof = self._certifier.prove_edge(qa, qb, budget=self._edge_queries)
        self._counter["queries"] += proof.queries
        return proof.proven


def plan(
    certifier: Certifier,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    config: FallbackConfig,
    seed: int,
) -> FallbackResult:
    """Plan start → goal with RRTConnect (OMPL seeded with ``seed``) under the query budget."""
    t0 = time.perf_counter()
    for name, q in (("start", q_start), ("goal", q_goal)):
        # OMPL waits for a valid goal until the termination condition fires, and no query is
        # spent while it waits: an invalid end would cost the whole wall-clock safety net
        if not certifier.model.checker.CheckConfigCollisionFree(np.asarray(q, dtype=float)):
            return FallbackResult(np.stack([q_start, q_goal]), False, time.perf_counter() - t0,
                                  f"rrtconnect: the {name} is in collision (1 query)", 1)
    direct = certifier.prove_edge(q_start, q_goal, budget=config.edge_queries)
    if direct.proven:  # the trivial plan first
        return FallbackResult(np.stack([q_start, q_goal]), True, time.perf_counter() - t0,
                              "direct edge", direct.queries)
    counter = {"queries": direct.queries, "safety_net": False}
    seed_ompl(seed)
    n = len(q_start)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(q_lower[i]))
        bounds.setHigh(i, float(q_upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    checker = certifier.model.checker

    def valid(state) -> bool:
        counter["queries"] += 1
        return bool(checker.CheckConfigCollisionFree(np.array([state[i] for i in range(n)])))

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    motion = _ProvenMotion(info, certifier, counter, config.edge_queries, n)
    info.setMotionValidator(motion)
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(q_start[i])
        goal[i] = float(q_goal[i])
    setup.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(info)
    if config.range_rad is not None:
        planner.setRange(config.range_rad)
    setup.setPlanner(planner)
    setup.setup()

    def stop() -> bool:
        if counter["queries"] >= config.max_queries:
            return True
        if time.perf_counter() - t0 > config.time_limit_s:
            counter["safety_net"] = True
            return True
        return False

    solved = setup.solve(ob.PlannerTerminationCondition(stop))
    spent = f"{counter['queries']} queries"
    if counter["safety_net"]:
        spent += "; wall-clock safety net fired: result depends on load"
    if not setup.haveExactSolutionPath():
        return FallbackResult(np.stack([q_start, q_goal]), False, time.perf_counter() - t0,
                              f"rrtconnect: {solved} ({spent})", counter["queries"])
    states = setup.getSolutionPath().getStates()
    waypoints = np.array([[s[i] for i in range(n)] for s in states])
    waypoints[0], waypoints[-1] = q_start, q_goal
    return FallbackResult(waypoints, True, time.perf_counter() - t0,
                          f"rrtconnect solved, {len(waypoints)} waypoints ({spent})",
                          counter["queries"])
