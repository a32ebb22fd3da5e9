"""The paper's 17 features per seed, and a context vector per scene (numpy only).

Per seed (one row of F, in this order):

 0      joint-space length of the seed
 1      task-space length of the tool centre point's path
 2–4    tool centre point xyz at the exploration point
 5–7    the distance field (CHOMP's: smallest sphere-to-obstacle clearance of the arm) at the
        quarter points (25%, 50%, 75% of joint-space arc length) of the seed
 8–11   joints 1–4 at the exploration point (zero-padded for arms with fewer joints)
 12–15  joints 1–4 at the goal
 16     whether the seed's left/right arm posture matches the goal's elbow side
        (1 match, 0 mismatch, 0.5 when the goal's elbow is within ``NEUTRAL_ELBOW_M`` of the
        shoulder–wrist plane)

With ``features.seed_clearance`` three more per seed follow (:func:`whole_seed_features`):

 17     the smallest sphere clearance over every waypoint of the seed (m)
 18     the summed penetration depth over its waypoints (m)
 19     the fraction of its waypoints in collision

The context vector X (for Algorithm 1) holds what the scene looks like from the robot: target
position, start and goal configurations, the goal's elbow side, the straight-line seed's 17
features, and the distance field probed at fixed points in the target's frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolbox.manipulation.scene.obstacles import ObstacleSet, signed_distance
from toolbox.manipulation.robot.kinematics import ArmKinematics
from toolbox.manipulation.seeds.library import Seed
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.robot.kinematics import elbow_offset_m

N_SEED_FEATURES = 17
SEED_FEATURE_NAMES = (
    "joint_length_rad", "task_length_m", "explore_x_m", "explore_y_m", "explore_z_m",
    "clearance_q1_m", "clearance_q2_m", "clearance_q3_m",
    "explore_q1", "explore_q2", "explore_q3", "explore_q4",
    "goal_q1", "goal_q2", "goal_q3", "goal_q4", "same_side_as_goal",
)
WHOLE_SEED_FEATURE_NAMES = ("min_clearance_m", "penetration_sum_m", "fraction_in_collision")
NEUTRAL_ELBOW_M = 0.03
#: probe points of the context vector, in the target's frame (u away from base, v left, z up)
PROBE_U_M = (-0.3, -0.15, 0.0)
PROBE_V_M = (-0.25, 0.0, 0.25)
PROBE_Z_M = (0.3, 0.6)


def _first4(q: np.ndarray) -> np.ndarray:
    """The first four joints (zero-padded for shorter arms)."""
    q = np.asarray(q, dtype=float)[:4]
    return q if len(q) == 4 else np.concatenate([q, np.zeros(4 - len(q))])


def _at_fractions(path: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = fractions * cum[-1]
    return np.stack([np.interp(s, cum, path[:, j]) for j in range(path.shape[1])], axis=1)


def seed_features(
    kin: ArmKinematics, seeds: Sequence[Seed], q_goal: np.ndarray, boxes: ObstacleSet
) -> np.ndarray:
    """The 17 features of each seed, (n_seeds, 17); one batched kinematics call for all."""
    if not seeds:
        return np.zeros((0, N_SEED_FEATURES))
    goal_offset = elbow_offset_m(kin, q_goal)
    goal_side = 0.0 if abs(goal_offset) < NEUTRAL_ELBOW_M else float(np.sign(goal_offset))
    quarters = np.array([0.25, 0.5, 0.75])
    paths = [np.asarray(s.waypoints, dtype=float) for s in seeds]
    lengths = [len(p) for p in paths]
    explore = np.array([s.explore for s in seeds])
    quarter_q = np.concatenate([_at_fractions(p, quarters) for p in paths])
    tool = kin.tool_positions(np.concatenate(paths + [explore]))
    field = clearance(kin, quarter_q, boxes).reshape(len(seeds), 3)
    rows = []
    offset = 0
    for i, (seed, path, n) in enumerate(zip(seeds, paths, lengths)):
        joint_length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        tool_path = tool[offset:offset + n]
        offset += n
        task_length = float(np.linalg.norm(np.diff(tool_path, axis=0), axis=1).sum())
        if goal_side == 0.0 or seed.side == 0.0:
            same = 0.5
        else:
            same = 1.0 if seed.side == goal_side else 0.0
        rows.append(np.concatenate([
            [joint_length, task_length], tool[-len(seeds) + i], field[i], _first4(seed.explore),
            _first4(q_goal), [same],
        ]))
    return np.array(rows, dtype=float)


def whole_seed_features(kin: ArmKinematics, seeds: Sequence[Seed], boxes: ObstacleSet) -> np.ndarray:
    """The seeds' clearance over every waypoint, (n_seeds, 3): the smallest sphere
    clearance, the summed penetration depth and the fraction of waypoints in collision."""
    if not seeds:
        return np.zeros((0, len(WHOLE_SEED_FEATURE_NAMES)))
    paths = [np.asarray(s.waypoints, dtype=float) for s in seeds]
    c = clearance(kin, np.concatenate(paths), boxes)
    bounds = np.cumsum([0] + [len(p) for p in paths])
    rows = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        ci = c[a:b]
        rows.append([ci.min(), np.maximum(-ci, 0.0).sum(), float((ci < 0.0).mean())])
    return np.array(rows, dtype=float)


def context_features(
    kin: ArmKinematics,
    target_center: np.ndarray,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    straight_line: Seed,
    boxes: ObstacleSet,
    straight_line_features: np.ndarray | None = None,
) -> np.ndarray:
    """Context vector of a scene (see the module docstring); ``straight_line_features``, the
    straight line's row of :func:`seed_features` when the caller has it already."""
    xy = np.asarray(target_center[:2], dtype=float)
    u = xy / max(np.linalg.norm(xy), 1e-9)
    v = np.array([-u[1], u[0]])
    probes = []
    for du in PROBE_U_M:
        for dv in PROBE_V_M:
            for z in PROBE_Z_M:
                p = xy + du * u + dv * v
                probes.append([p[0], p[1], z])
    d, _ = signed_distance(np.array(probes), boxes)
    probe = d.min(axis=1) if d.shape[-1] else np.full(len(probes), 1.0)
    sl = (seed_features(kin, [straight_line], q_goal, boxes)[0] if straight_line_features is None
          else np.asarray(straight_line_features, dtype=float))
    return np.concatenate([
        np.asarray(target_center, dtype=float), q_start, q_goal,
        [elbow_offset_m(kin, q_goal)], sl, np.minimum(probe, 1.0),
    ])
