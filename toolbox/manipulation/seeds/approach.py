"""A goal approach for every library seed: the last edge backs the tool out along its axis.

A goal inside a shelf, a box or a cage is reached by sliding the tool in along its own axis;
a seed whose last waypoints come at the goal from the side leaves CHOMP in a local minimum
with the hand or the wrist through a board. With ``seeds.goal_approach_m`` set, the scene's
*pre-goal* configuration (the goal's tool pose moved back by that distance along the tool
frame's ``goal_approach_axis``, orientation held) is found by damped least squares on the
numpy kinematics, starting at the goal configuration, and every library seed is bent so that
its second-to-last waypoint is the pre-goal configuration: waypoint ``i`` of ``n`` moves by
``i / (n − 2)`` of the change the second-to-last one needs, so the start stays and the seed's
shape is kept. Where the least squares do not reach the pose the seeds stay as they were.
Holding the tool's orientation needs 6 or more planned joints (the domain says so otherwise).
"""

from __future__ import annotations

import numpy as np

from toolbox.manipulation.robot.kinematics import PRISMATIC, ArmKinematics

#: damped least squares: iterations, damping, and the pose error that counts as reached
IK_ITERATIONS = 50
IK_DAMPING = 1e-2
IK_TOLERANCE = 1e-5  # metres and radians


def tool_jacobian(kin: ArmKinematics, q: np.ndarray,
                  link_poses: np.ndarray | None = None) -> np.ndarray:
    """Geometric Jacobian of the tool frame at ``q`` in world: linear rows then angular, (6, n)
    (``link_poses``: the arm's at ``q``, (1, n+1, 4, 4), when the caller has them)."""
    poses = kin.link_poses(q[None]) if link_poses is None else link_poses
    tool = kin.tool_poses(q[None], poses)[0]
    axes = kin.world_axes(poses)[0]  # (n, 3)
    origins = poses[0, 1:, :3, 3]
    linear = np.cross(axes, tool[:3, 3] - origins)
    angular = axes.copy()
    prismatic = kin.joint_kinds == PRISMATIC
    linear[prismatic], angular[prismatic] = axes[prismatic], 0.0
    return np.vstack([linear.T, angular.T])


def _rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world) that turns ``R`` into ``R_target``."""
    E = R_target @ R.T
    w = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    s, c = np.linalg.norm(w), 0.5 * (np.trace(E) - 1.0)
    return w if s < 1e-12 else w * (np.arctan2(s, c) / s)


def pre_goal(kin: ArmKinematics, q_goal: np.ndarray, distance_m: float,
             axis_tool: np.ndarray) -> np.ndarray | None:
    """The configuration whose tool pose is the goal's moved back ``distance_m`` along the
    tool frame's ``axis_tool`` (orientation held), within the joint limits; None when the
    least squares do not reach it."""
    X_goal = kin.tool_poses(q_goal[None])[0]
    axis = np.asarray(axis_tool, dtype=float)
    p_target = X_goal[:3, 3] - distance_m * (X_goal[:3, :3] @ (axis / np.linalg.norm(axis)))
    q = np.array(q_goal, dtype=float)
    for _ in range(IK_ITERATIONS):
        poses = kin.link_poses(q[None])
        X = kin.tool_poses(q[None], poses)[0]
        error = np.concatenate([p_target - X[:3, 3], _rotation_error(X_goal[:3, :3], X[:3, :3])])
        if np.abs(error).max() < IK_TOLERANCE:
            return q
        J = tool_jacobian(kin, q, poses)
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + IK_DAMPING**2 * np.eye(6), error),
                    kin.q_lower, kin.q_upper)
    return None


def bend_to(waypoints: np.ndarray, q_pre: np.ndarray) -> np.ndarray:
    """``waypoints`` bent so that the second-to-last one is ``q_pre``; the ends stay."""
    n = len(waypoints)
    weight = np.minimum(np.arange(n) / (n - 2), 1.0)
    weight[-1] = 0.0
    return waypoints + weight[:, None] * (q_pre - waypoints[n - 2])[None, :]


__all__ = ["bend_to", "pre_goal", "tool_jacobian"]
