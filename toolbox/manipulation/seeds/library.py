"""The seed library: 30 initial trajectories (the paper's control library) and the straight line.

Seed ``i`` goes start → a left- or right-arm posture (the prefix) → an exploration point →
goal, piecewise straight in joint space; the ``n_direct`` seeds after them leave the prefix out. The exploration point is the midpoint of the scene's
own start→goal straight line plus an offset that is drawn once from ``library_seed`` and fixed
per seed index, so seed ``i`` means the same thing in every scene (Algorithm 1's classes are
the seed indices). The first ``n_left`` seeds take the left posture, the others the right one.

The postures are real arm configurations in front of the robot, hand above the near table
edge, elbow swung to the left (right) of the shoulder–wrist plane; the right posture is the
left one mirrored through the robot's xz plane (joints 1, 3, 5, 7 change sign). Both turn
with the start's joint 1, so the prefix stays short whatever the start's yaw. These are the
shipped iiwa14's; another robot names its own postures in the scenario, or gets them
computed (:mod:`toolbox.manipulation.seeds.postures`), or uses direct seeds.

``straight_line`` is the paper's "No Seed" baseline: straight from start to goal. A scene's
seeds come as :class:`Seeds`: the straight line and the library, each by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from toolbox.manipulation.seeds.approach import bend_to
from toolbox.manipulation.seeds.config import SeedLibraryConfig


#: reference action id of the complete planner (OMPL RRTConnect), see fallback.py
FALLBACK = "rrt_connect"


STRAIGHT_LINE = "straight_line"

#: Left-arm posture for a start yaw of 0 (elbow 0.2 m left of the shoulder–wrist plane,
#: tool at about (0.42, 0.15, 0.48) m pointing down); found once by constrained least squares
#: near the default start posture.
LEFT_POSTURE = np.array([-1.299, -0.502, 1.254, -1.781, 0.497, 1.218, 0.0])
MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
RIGHT_POSTURE = LEFT_POSTURE * MIRROR
#: Joint 1 of the start posture the two postures were found for.
POSTURE_REFERENCE_YAW = 0.0


@dataclass(frozen=True)
class Seed:
    """One seed trajectory in one scene: waypoints and what the features need."""

    action_id: str
    waypoints: np.ndarray  # (n_waypoints, n_joints), first = start, last = goal
    explore: np.ndarray  # (n_joints,) the exploration point (the goal for the straight line)
    side: float  # +1 left posture, -1 right posture, 0 straight line or direct seed
    vertices: np.ndarray  # (n_vertices, n_joints) corners of the piecewise-straight path


@dataclass(frozen=True)
class Seeds:
    """The seeds of one scene: the straight line (a reference action) and the library's seeds
    in :func:`seed_ids` order (the action order of the domain)."""

    straight: Seed
    library: tuple[Seed, ...]
    _by_id: dict[str, Seed] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_id = {s.action_id: s for s in (self.straight, *self.library)}
        object.__setattr__(self, "_by_id", by_id)

    def ids(self) -> list[str]:
        """Every seed's action id: the straight line's, then the library's."""
        return list(self._by_id)

    def by_id(self, action_id: str) -> Seed:
        """The seed of ``action_id``; ``ValueError`` naming the choices if there is none."""
        try:
            return self._by_id[action_id]
        except KeyError:
            raise ValueError(f"unknown seed id {action_id!r}; choose from {self.ids()}") from None


def seed_ids(config: SeedLibraryConfig, n_data: int = 0) -> list[str]:
    """Action ids: left, right and direct seeds, then ``n_data`` seeds of the library file."""
    left = [f"left_{i:02d}" for i in range(config.n_left)]
    right = [f"right_{i:02d}" for i in range(config.n_right)]
    direct = [f"direct_{i:02d}" for i in range(config.n_direct)]
    return left + right + direct + [f"data_{i:02d}" for i in range(n_data)]


def exploration_offsets(config: SeedLibraryConfig, n_joints: int = 7) -> np.ndarray:
    """The fixed per-index offsets, (n_seeds, n_joints), from ``library_seed`` alone."""
    rng = np.random.default_rng(np.random.SeedSequence(config.library_seed))
    n = config.n_left + config.n_right + config.n_direct
    return rng.normal(0.0, config.perturbation_scale_rad, size=(n, n_joints))


def resample_path(vertices: np.ndarray, n_waypoints: int) -> np.ndarray:
    """Points equally spaced in joint-space arc length along a polyline (ends kept)."""
    vertices = np.asarray(vertices, dtype=float)
    seg = np.linalg.norm(np.diff(vertices, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if cum[-1] <= 1e-12:
        return np.repeat(vertices[:1], n_waypoints, axis=0)
    s = np.linspace(0.0, cum[-1], n_waypoints)
    out = np.stack([np.interp(s, cum, vertices[:, j]) for j in range(vertices.shape[1])], axis=1)
    out[0], out[-1] = vertices[0], vertices[-1]
    return out


def postures_for_start(q_start: np.ndarray, postures: tuple | None = None,
                       turn_with_start: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Left and right postures (the iiwa14's when ``postures`` is None) turned with the
    start's joint 1."""
    left, right = (LEFT_POSTURE, RIGHT_POSTURE) if postures is None else postures
    turn = np.zeros(len(q_start))
    if turn_with_start:
        turn[0] = q_start[0] - POSTURE_REFERENCE_YAW
    return (None if left is None else left + turn), (None if right is None else right + turn)


def straight_line(q_start: np.ndarray, q_goal: np.ndarray, n_waypoints: int) -> Seed:
    vertices = np.stack([q_start, q_goal])
    return Seed(STRAIGHT_LINE, resample_path(vertices, n_waypoints), q_goal.copy(), 0.0,
                vertices)


def build_library(
    config: SeedLibraryConfig,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    postures: tuple | None = None,
    data: tuple[np.ndarray, np.ndarray] | None = None,
    q_pre_goal: np.ndarray | None = None,
) -> list[Seed]:
    """The library's seeds for one scene, in :func:`seed_ids` order. ``postures``: the robot's
    (left, right) posture waypoints; None = the shipped iiwa14's. ``data``: the knots' fractions
    and residuals of a learned library (:mod:`toolbox.manipulation.seeds.data`).
    ``q_pre_goal``: every seed is bent to pass it just before the goal
    (:mod:`toolbox.manipulation.seeds.approach`)."""
    offsets = exploration_offsets(config, len(q_start))
    left, right = postures_for_start(q_start, postures, config.turn_postures_with_start)
    midpoint = 0.5 * (q_start + q_goal)
    margin = 0.02
    seeds = []
    for i, action_id in enumerate(seed_ids(config)):  # the library file's seeds come after
        side = 1.0 if i < config.n_left else (-1.0 if i < config.n_left + config.n_right else 0.0)
        explore = np.clip(midpoint + offsets[i], q_lower + margin, q_upper - margin)
        if side == 0.0:
            vertices = np.stack([q_start, explore, q_goal])
        else:
            posture = np.clip(left if side > 0 else right, q_lower + margin, q_upper - margin)
            vertices = np.stack([q_start, posture, explore, q_goal])
        seeds.append(Seed(action_id, resample_path(vertices, config.n_waypoints), explore,
                          side, vertices))
    if data is not None:
        fractions, residuals = data
        line = (1.0 - fractions)[:, None] * q_start + fractions[:, None] * q_goal
        for i, residual in enumerate(residuals):
            knots = np.clip(line + residual, q_lower + margin, q_upper - margin)
            vertices = np.vstack([q_start, knots, q_goal])
            seeds.append(Seed(f"data_{i:02d}", resample_path(vertices, config.n_waypoints),
                              knots[len(knots) // 2], 0.0, vertices))
    if q_pre_goal is not None:
        seeds = [_bent(seed, q_pre_goal, q_lower, q_upper) for seed in seeds]
    return seeds


def _bent(seed: Seed, q_pre_goal: np.ndarray, q_lower: np.ndarray, q_upper: np.ndarray) -> Seed:
    waypoints = bend_to(seed.waypoints, q_pre_goal)
    waypoints[1:-1] = np.clip(waypoints[1:-1], q_lower, q_upper)
    return Seed(seed.action_id, waypoints, seed.explore, seed.side, waypoints.copy())
