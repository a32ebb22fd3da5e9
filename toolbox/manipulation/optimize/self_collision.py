"""CHOMP's self-collision term: which pairs of the arm's spheres it keeps apart, and the push.

A pair is kept when its spheres ride on different links (spheres of one link never move
against each other), the checker does not filter their bodies' collisions (adjacent bodies,
the SRDF's ``disable_collisions``, the scenario's own list) and the two spheres do not overlap
at any of :data:`SAMPLES` configurations, drawn uniformly within the joint limits, that the
checker finds free of self-collision. A spherized model is coarse: two spheres that overlap
where the real geometry is free would push the arm out of postures it may take. The spheres of
the bodies welded to the base stand still and join as partners of the moving ones.

The term only steers CHOMP; success is still decided by the checker on the real geometry.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from toolbox.manipulation.scene.broad_phase import near_pairs, with_base_centers
from toolbox.manipulation.robot.kinematics import ArmKinematics
from toolbox.manipulation.robot.config import RobotConfig

#: collision-free configurations a kept pair must not overlap at (drawn with a fixed seed)
SAMPLES = 4000
_SAMPLE_SEED = 20260615


@dataclass(frozen=True)
class SelfCollisionPairs:
    """Sphere pairs: ``first`` a moving sphere, ``second`` a moving sphere (< S) or a base
    sphere (S + its index among the base spheres)."""

    first: np.ndarray  # (P,) int
    second: np.ndarray  # (P,) int
    radius_sum: np.ndarray  # (P,)
    base_center_W: np.ndarray  # (K, 3) the base spheres' centres in world

    def __len__(self) -> int:
        return len(self.first)


def _pair_offsets(pairs: SelfCollisionPairs,
                  centers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From each pair's second sphere centre to its first (B, P, 3), its length (B, P) and
    the pairs' signed distances (B, P)."""
    every = with_base_centers(pairs, centers)
    diff = every[:, pairs.first] - every[:, pairs.second]
    length = np.sqrt(np.einsum("bpi,bpi->bp", diff, diff))
    return diff, length, length - pairs.radius_sum


def pair_distances(pairs: SelfCollisionPairs,
                   centers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distances between each pair's spheres (B, P), and the unit vectors from the
    second sphere's centre to the first's (B, P, 3), for moving-sphere centres (B, S, 3)."""
    diff, length, d = _pair_offsets(pairs, centers)
    return d, diff / np.maximum(length, 1e-12)[..., None]


def pair_clearance(kin: ArmKinematics, pairs: SelfCollisionPairs, link_poses: np.ndarray,
                   centers: np.ndarray) -> np.ndarray:
    """Smallest signed distance over the pairs at each configuration, (B,), for the arm's
    link poses (B, n+1, 4, 4) and moving-sphere centres (B, S, 3) there."""
    return near_pairs(kin, pairs, link_poses, centers, -np.inf)[5]


def self_clearance(kin: ArmKinematics, pairs: SelfCollisionPairs, q: np.ndarray) -> np.ndarray:
    """Smallest signed distance over the pairs at each configuration, (B,)."""
    poses = kin.link_poses(np.atleast_2d(q))
    return pair_clearance(kin, pairs, poses, kin.sphere_centers(None, poses))


def self_forces(kin: ArmKinematics, pairs: SelfCollisionPairs, link_poses: np.ndarray,
                centers: np.ndarray, hinge, eps: float, cap_m: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gradient of the pairs' hinge cost with respect to every moving sphere centre
    (B, S, 3), the cost (B,) and the smallest pair distance (B,) at each configuration (with
    ``cap_m``, the smaller of it and ``max(eps, cap_m)``). Only the pairs the broad phase
    cannot rule out are measured; the answer is the dense one."""
    n_b, n_s = centers.shape[:2]
    if not len(pairs):
        return np.zeros_like(centers), np.zeros(n_b), np.full(n_b, np.inf)
    within = eps if cap_m is None else max(eps, cap_m)
    b_idx, p_idx, diff, length, d, smallest = near_pairs(kin, pairs, link_poses, centers, within,
                                                         exact_minimum=cap_m is None)
    pay = d < eps  # only the pairs that pay need their direction
    b_idx, p_idx = b_idx[pay], p_idx[pay]
    cost, dc = hinge(d[pay], eps)
    unit = diff[pay] / np.maximum(length[pay], 1e-12)[:, None]
    push = unit * dc[:, None]  # d's gradient at the first sphere is +unit
    first, second = pairs.first[p_idx], pairs.second[p_idx]
    moving = second < n_s  # the base spheres take no force
    flat = np.concatenate([b_idx * n_s + first, b_idx[moving] * n_s + second[moving]])
    forces = np.concatenate([push, -push[moving]])
    v = np.stack([np.bincount(flat, forces[:, i], minlength=n_b * n_s) for i in range(3)],
                 axis=1).reshape(n_b, n_s, 3)
    return v, np.bincount(b_idx, cost, minlength=n_b), smallest


@functools.cache
def _pairs(robot_json: str) -> SelfCollisionPairs:
    from pydrake.common import Parallelism

    from toolbox.manipulation.robot.chain import arm_kinematics
    from toolbox.manipulation.robot.plant import build_scene_model

    robot = RobotConfig.model_validate_json(robot_json)
    kin = arm_kinematics(robot)
    model = build_scene_model(None, 0.01, robot)  # the robot alone: every collision is its own
    filtered = model.checker.GetFilteredCollisionMatrix()
    body = {name: int(model.plant.GetBodyByName(name, model.arm).index())
            for name in set(kin.sphere_body) | set(kin.base_sphere_body)}
    names = kin.sphere_body + kin.base_sphere_body
    links = np.concatenate([kin.sphere_link, np.zeros(len(kin.base_sphere_body), dtype=int)])
    radii = np.concatenate([kin.sphere_radius, kin.base_sphere_radius])
    n_s = len(kin.sphere_body)
    first, second = np.triu_indices(len(names), 1)
    first, second = first[first < n_s], second[first < n_s]  # a base sphere is never first
    unfiltered = np.array([filtered[body[names[i]], body[names[j]]] == 0
                           for i, j in zip(first, second)], dtype=bool)
    keep = (links[first] != links[second]) & unfiltered
    base_W = (kin.base_sphere_center_L0 @ kin.X_W_L0[:3, :3].T + kin.X_W_L0[:3, 3]
              if len(kin.base_sphere_body) else np.zeros((0, 3)))
    candidates = SelfCollisionPairs(first[keep], second[keep],
                                    radii[first[keep]] + radii[second[keep]], base_W)
    if not len(candidates):
        return candidates
    rng = np.random.default_rng(_SAMPLE_SEED)
    q = rng.uniform(kin.q_lower, kin.q_upper, size=(SAMPLES, kin.n_joints))
    free = np.array(model.checker.CheckConfigsCollisionFree(q, parallelize=Parallelism(1)),
                    dtype=bool)
    if not free.any():
        return SelfCollisionPairs(first[:0], second[:0], radii[:0], base_W)
    d, _ = pair_distances(candidates, kin.sphere_centers(q[free]))
    apart = d.min(axis=0) >= 0.0
    return SelfCollisionPairs(candidates.first[apart], candidates.second[apart],
                              candidates.radius_sum[apart], base_W)


def self_collision_pairs(robot: RobotConfig) -> SelfCollisionPairs:
    """The sphere pairs CHOMP keeps apart for ``robot``, found once per process."""
    return _pairs(robot.model_dump_json())


__all__ = ["SAMPLES", "SelfCollisionPairs", "pair_clearance", "pair_distances", "self_clearance",
           "self_collision_pairs", "self_forces"]
