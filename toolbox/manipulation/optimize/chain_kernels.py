"""CHOMP's compiled kinematics (numba): the link poses, points fixed in links and the chain rule
from workspace forces on the spheres to joint-space gradients.

The numpy path (:meth:`ArmKinematics.link_poses <toolbox.manipulation.robot.kinematics.ArmKinematics.link_poses>`,
:func:`~toolbox.manipulation.robot.kinematics.points_on_links`,
:meth:`ArmKinematics.joint_space_gradient <toolbox.manipulation.robot.kinematics.ArmKinematics.joint_space_gradient>`
after CHOMP's sums by link) is the reference. The points are that computation bit for bit (the
same products summed in the same order); the poses and the gradients agree with it to rounding
(numpy multiplies the 4×4 poses and sums the spheres by link through BLAS, whose order of
additions is its own), as tests/manipulation/optimize/test_kernels.py checks. Every joint kind
:class:`~toolbox.manipulation.robot.kinematics.ArmKinematics` knows is covered: revolute about
+z, revolute about any unit axis, prismatic.
"""

from __future__ import annotations

import numpy as np

from toolbox.manipulation.optimize.jit import compiled
from toolbox.manipulation.robot.kinematics import PRISMATIC, ArmKinematics

#: joint motions as the kernels number them
_Z, _AXIS, _SLIDE = 0, 1, 2


@compiled
def chain_poses(q, X_W_L0, joint_parent_poses, axes, motion):
    """Poses of links 0..n in world (B, n+1, 4, 4) for ``q`` (B, n): ``motion[i]`` 0 turns
    joint ``i`` about +z, 1 about ``axes[i]``, 2 slides along it. (Indexed element by element:
    views of ``out`` make numba's compile several times slower.)"""
    n_b, n = q.shape[0], q.shape[1]
    out = np.empty((n_b, n + 1, 4, 4))
    A = np.empty((4, 4))  # the link's pose before its joint moves: parent pose @ F_i
    R = np.empty((3, 3))
    F = joint_parent_poses
    for b in range(n_b):
        for r in range(4):
            for c in range(4):
                out[b, 0, r, c] = X_W_L0[r, c]
        for i in range(n):
            for r in range(4):
                for c in range(4):
                    A[r, c] = (out[b, i, r, 0] * F[i, 0, c] + out[b, i, r, 1] * F[i, 1, c]) \
                        + (out[b, i, r, 2] * F[i, 2, c] + out[b, i, r, 3] * F[i, 3, c])
                    out[b, i + 1, r, c] = A[r, c]
            angle = q[b, i]
            if motion[i] == _Z:  # A @ Rz(q): only the first two columns change
                ci, si = np.cos(angle), np.sin(angle)
                for r in range(3):
                    out[b, i + 1, r, 0] = A[r, 0] * ci + A[r, 1] * si
                    out[b, i + 1, r, 1] = -A[r, 0] * si + A[r, 1] * ci
            elif motion[i] == _AXIS:  # A @ Rodrigues (kinematics._rotation_about)
                c, s = np.cos(angle), np.sin(angle)
                x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
                t = 1.0 - c
                R[0, 0], R[0, 1], R[0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
                R[1, 0], R[1, 1], R[1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
                R[2, 0], R[2, 1], R[2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
                for r in range(3):
                    for col in range(3):
                        out[b, i + 1, r, col] = A[r, 0] * R[0, col] + A[r, 1] * R[1, col] \
                            + A[r, 2] * R[2, col]
            else:  # slide along the axis
                for r in range(3):
                    out[b, i + 1, r, 3] = A[r, 3] + (A[r, 0] * axes[i, 0] + A[r, 1] * axes[i, 1]
                                                     + A[r, 2] * axes[i, 2]) * angle
    return out


@compiled
def link_points(link_poses, link, point_L):
    """Points fixed in links, in world (B, P, 3): point ``p`` at ``point_L[p]`` in link
    ``link[p]``, summed as ``((x c0 + y c1) + z c2) + origin`` like the numpy path."""
    n_b, n_p = link_poses.shape[0], link.shape[0]
    out = np.empty((n_b, n_p, 3))
    for b in range(n_b):
        for p in range(n_p):
            X = link_poses[b, link[p]]
            c0, c1, c2 = point_L[p, 0], point_L[p, 1], point_L[p, 2]
            for i in range(3):
                out[b, p, i] = ((X[i, 0] * c0 + X[i, 1] * c1) + X[i, 2] * c2) + X[i, 3]
    return out


@compiled
def chain_gradient(link_poses, centers, v, sphere_link, axes, prismatic):
    """Joint-space gradient (B, n) of the forces ``v`` (B, S, 3) on the spheres at ``centers``
    (link ``sphere_link[s]``): joint ``j`` (axis ``axes[j]`` in its frame) gets
    ``a · (Σ p × v − o × Σ v)`` over the spheres it moves, ``a · Σ v`` when it slides."""
    n_b, n_s, n = centers.shape[0], centers.shape[1], link_poses.shape[1] - 1
    grad = np.empty((n_b, n))
    by_link = np.empty((n + 1, 6))  # Σ p × v, Σ v per link
    acc = np.empty(6)
    for b in range(n_b):
        by_link[:, :] = 0.0
        for s in range(n_s):
            p, w, row = centers[b, s], v[b, s], by_link[sphere_link[s]]
            row[0] += p[1] * w[2] - p[2] * w[1]
            row[1] += p[2] * w[0] - p[0] * w[2]
            row[2] += p[0] * w[1] - p[1] * w[0]
            row[3] += w[0]
            row[4] += w[1]
            row[5] += w[2]
        acc[:] = 0.0
        for j in range(n, 0, -1):  # joint j (1..n) moves links j..n
            for i in range(6):
                acc[i] += by_link[j, i]
            X = link_poses[b, j]
            total = 0.0
            for i in range(3):
                a = X[i, 0] * axes[j - 1, 0] + X[i, 1] * axes[j - 1, 1] + X[i, 2] * axes[j - 1, 2]
                if prismatic[j - 1]:
                    m = acc[3 + i]
                else:
                    k, l = (i + 1) % 3, (i + 2) % 3
                    m = acc[i] - (X[k, 3] * acc[3 + l] - X[l, 3] * acc[3 + k])
                total += a * m
            grad[b, j - 1] = total
    return grad


def _chain(kin: ArmKinematics) -> tuple[np.ndarray, ...]:
    """The kernels' arrays of ``kin`` (kept on it, a frozen dataclass): base pose, joint frames,
    axes, motions, prismatic flags, sphere links and centres."""
    chain = kin.__dict__.get("_kernel_chain")
    if chain is None:
        motion = np.array([{"z": _Z, "axis": _AXIS}.get(m, _SLIDE) for m in kin._motion],
                          dtype=np.int64)
        chain = tuple(np.ascontiguousarray(a) for a in (
            np.asarray(kin.X_W_L0, dtype=float), np.asarray(kin.joint_parent_poses, dtype=float),
            np.asarray(kin.joint_axes, dtype=float).reshape(-1, 3), motion,
            np.asarray(kin.joint_kinds) == PRISMATIC, np.asarray(kin.sphere_link, dtype=np.int64),
            np.asarray(kin.sphere_center_L, dtype=float).reshape(-1, 3)))
        object.__setattr__(kin, "_kernel_chain", chain)
    return chain


def link_poses(kin: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """:func:`chain_poses` for ``kin`` at ``q`` (B, n) or (n,): (B, n+1, 4, 4)."""
    X0, F, axes, motion = _chain(kin)[:4]
    q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
    return chain_poses(q, X0, F, axes, motion)


def points(poses: np.ndarray, link: np.ndarray, point_L: np.ndarray) -> np.ndarray:
    """:func:`link_points` for any link and point arrays (B, P, 3)."""
    return link_points(np.ascontiguousarray(poses, dtype=float),
                       np.ascontiguousarray(link, dtype=np.int64),
                       np.ascontiguousarray(np.reshape(point_L, (-1, 3)), dtype=float))


def sphere_centers(kin: ArmKinematics, poses: np.ndarray) -> np.ndarray:
    """The arm's sphere centres in world (B, S, 3) at link poses (B, n+1, 4, 4)."""
    sphere_link, center_L = _chain(kin)[5:]
    return link_points(np.ascontiguousarray(poses, dtype=float), sphere_link, center_L)


def joint_gradient(kin: ArmKinematics, poses: np.ndarray, centers: np.ndarray,
                   v: np.ndarray) -> np.ndarray:
    """:func:`chain_gradient` for ``kin``: the joint-space gradient (B, n) of forces ``v``
    (B, S, 3) on the spheres at ``centers``."""
    _, _, axes, _, prismatic, sphere_link, _ = _chain(kin)
    return chain_gradient(np.ascontiguousarray(poses, dtype=float),
                          np.ascontiguousarray(centers, dtype=float),
                          np.ascontiguousarray(v, dtype=float), sphere_link, axes, prismatic)


def warm_up() -> None:
    """Compile the kernels (or load them from numba's cache) on a one-joint chain."""
    one, eye = np.zeros(1, dtype=np.int64), np.eye(4)
    poses = chain_poses(np.zeros((1, 1)), eye, eye[None].copy(), np.zeros((1, 3)), one)
    centers = link_points(poses, one + 1, np.zeros((1, 3)))
    chain_gradient(poses, centers, centers, one + 1, np.zeros((1, 3)), one == 1)


__all__ = ["chain_gradient", "chain_poses", "joint_gradient", "link_points", "link_poses",
           "points", "sphere_centers", "warm_up"]
