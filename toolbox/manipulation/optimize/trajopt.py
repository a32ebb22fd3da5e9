"""Drake ``KinematicTrajectoryOptimization`` solved by SNOPT, seeded with a library seed.

The path is a B-spline; costs are duration and path length; constraints are the fixed start
and goal, position and velocity bounds, a duration range and
``MinimumDistanceLowerBoundConstraint`` at interior sample points (on the end points it makes
the problem infeasible when the goal is close to the target). SNOPT stops on its major and
minor iteration limits, which do not depend on the machine's load (without them some solves
here ran 12–35 s); a wall-clock safety net (:func:`safety_net`) names itself in the status when
it fires.

The result is sampled into waypoints; whether it succeeded is for
:func:`toolbox.manipulation.judge.certify.certify` to say (it may collide between the collision
samples).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import BsplineBasis, KnotVectorType
from pydrake.multibody.inverse_kinematics import MinimumDistanceLowerBoundConstraint
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import SnoptSolver, SolverOptions
from pydrake.trajectories import BsplineTrajectory

from toolbox.manipulation.judge.collision import execution_time_s
from toolbox.manipulation.optimize.config import KinematicTrajoptConfig
from toolbox.manipulation.robot.plant import SceneModel
from toolbox.manipulation.robot.safety_net import SafetyNetFired
from toolbox.manipulation.robot.safety_net import safety_net


@dataclass(frozen=True)
class TrajoptResult:
    trajectory: np.ndarray  # (n_waypoints, 7)
    time_s: float
    status: str
    solver_success: bool


def _seed_spline(seed_waypoints: np.ndarray, config: KinematicTrajoptConfig,
                 duration_s: float) -> BsplineTrajectory:
    """B-spline whose control points follow the seed at the basis' Greville abscissae."""
    basis = BsplineBasis(config.spline_order, config.num_control_points,
                         KnotVectorType.kClampedUniform, 0.0, duration_s)
    knots = np.asarray(basis.knots())
    k = config.spline_order
    greville = np.array([knots[i + 1:i + k].mean() for i in range(config.num_control_points)])
    s_seed = np.linspace(0.0, duration_s, len(seed_waypoints))
    control = [
        np.array([np.interp(t, s_seed, seed_waypoints[:, j]) for j in range(7)]).reshape(7, 1)
        for t in greville
    ]
    return BsplineTrajectory(basis, control)


def optimize(
    seed_waypoints: np.ndarray,
    model: SceneModel,
    config: KinematicTrajoptConfig,
    n_waypoints: int,
) -> TrajoptResult:
    t0 = time.perf_counter()
    seed = np.asarray(seed_waypoints, dtype=float)
    q_start, q_goal = seed[0], seed[-1]
    plant, plant_context = model.plant, model.plant_context
    n_q = plant.num_positions()
    lo_T, hi_T = config.duration_range_s
    duration0 = float(np.clip(execution_time_s(seed, config.max_velocity_rad_s) * 1.2, lo_T, hi_T))

    trajopt = KinematicTrajectoryOptimization(n_q, config.num_control_points,
                                              config.spline_order, duration0)
    prog = trajopt.get_mutable_prog()
    trajopt.AddDurationCost(1.0)
    trajopt.AddPathLengthCost(1.0)
    trajopt.AddPositionBounds(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits())
    vmax = np.full(n_q, config.max_velocity_rad_s)
    trajopt.AddVelocityBounds(-vmax, vmax)
    trajopt.AddDurationConstraint(lo_T, hi_T)
    trajopt.AddPathPositionConstraint(q_start, q_start, 0.0).evaluator().set_description("start")
    trajopt.AddPathPositionConstraint(q_goal, q_goal, 1.0).evaluator().set_description("goal")
    collision = MinimumDistanceLowerBoundConstraint(
        plant, config.min_distance_m, plant_context, None,
        config.influence_distance_m - config.min_distance_m,
    )
    collision.set_description("minimum distance")
    for s in np.linspace(0.0, 1.0, config.num_collision_samples + 2)[1:-1]:
        trajopt.AddPathPositionConstraint(collision, float(s))
    trajopt.SetInitialGuess(_seed_spline(seed, config, duration0))

    options = SolverOptions()
    snopt = SnoptSolver.id()
    options.SetOption(snopt, "Major iterations limit", config.max_iterations)
    # minor iterations too: one major iteration alone can otherwise run for seconds
    options.SetOption(snopt, "Iterations limit", config.max_minor_iterations)
    try:
        with safety_net(prog, config.time_limit_s):
            result = SnoptSolver().Solve(prog, None, options)
    except SafetyNetFired as fired:
        guess = _seed_spline(seed, config, duration0)
        times = np.linspace(guess.start_time(), guess.end_time(), n_waypoints)
        waypoints = np.array([guess.value(t).ravel() for t in times])
        waypoints[0], waypoints[-1] = q_start, q_goal
        return TrajoptResult(waypoints, time.perf_counter() - t0, f"snopt stopped: {fired}", False)
    traj = trajopt.ReconstructTrajectory(result)
    times = np.linspace(traj.start_time(), traj.end_time(), n_waypoints)
    waypoints = np.array([traj.value(t).ravel() for t in times])
    waypoints[0], waypoints[-1] = q_start, q_goal  # the spline is clamped there to tolerance
    status = f"snopt {result.get_solution_result().name}"
    return TrajoptResult(waypoints, time.perf_counter() - t0, status, bool(result.is_success()))
