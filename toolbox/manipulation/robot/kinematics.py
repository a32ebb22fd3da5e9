"""Batched forward kinematics of a serial arm in numpy (no Drake at call time).

The chain, joint limits and collision spheres are read once from the Drake plant
(:func:`toolbox.manipulation.robot.chain.arm_kinematics`) into an :class:`ArmKinematics`, plain
arrays that pickle. Tests check the link poses, the tool pose and the sphere centres against
the plant (to 1e-9) for every shipped robot.

Any serial chain of revolute and prismatic joints about any axis: "link ``i``" (1..n) is the
frame that joint ``i`` moves (its child-side frame M), link 0 the base body. Link ``i``'s pose
is ``X_W_L(i-1) @ F_i @ J_i(q_i)`` where ``F_i`` is the fixed pose of joint ``i``'s frame in
link ``i-1`` and ``J_i`` turns about (revolute) or slides along (prismatic) the joint's unit
axis. Joints about +z (the iiwa's every joint) take a fast path.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def elbow_offset_m(kin: ArmKinematics, q: np.ndarray) -> float:
    """Signed distance of the elbow from the vertical shoulder–wrist plane (+ = left): the
    origins of links 2, 4 and 6 (a 7-DOF arm's shoulder, elbow and wrist); 0 for shorter arms."""
    if kin.n_joints < 6:
        return 0.0
    poses = kin.link_poses(np.atleast_2d(q))[0]
    shoulder, elbow, wrist = poses[2, :3, 3], poses[4, :3, 3], poses[6, :3, 3]
    normal = np.cross([0.0, 0.0, 1.0], wrist - shoulder)
    norm = np.linalg.norm(normal)
    return float(normal @ (elbow - shoulder) / norm) if norm > 1e-9 else 0.0


REVOLUTE, PRISMATIC = 0, 1


def points_on_links(link_poses: np.ndarray, link: np.ndarray, point_L: np.ndarray) -> np.ndarray:
    """Points fixed in links, in world: point ``i`` at ``point_L[i]`` in link ``link[i]``'s
    frame, for link poses (B, n+1, 4, 4); (B, P, 3)."""
    # gathered with the frame's columns as rows, so each column below is contiguous
    X = np.swapaxes(link_poses[:, :, :3, :], 2, 3)[:, link]  # (B, P, 4, 3)
    c = point_L
    # summed in the order ((x c0 + y c1) + z c2) + origin, as the plain expression does: the
    # same values bit for bit (a NaN may come out with the other sign bit)
    out = X[:, :, 0] * c[:, 0:1]
    out += X[:, :, 1] * c[:, 1:2]
    out += X[:, :, 2] * c[:, 2:3]
    out += X[:, :, 3]
    return out


def _rotation_about(axis: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Rodrigues rotations about a unit ``axis`` for cosines ``c`` and sines ``s``, (B, 3, 3)."""
    x, y, z = axis
    t = 1.0 - c
    R = np.empty(c.shape + (3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    return R


@dataclass(frozen=True)
class ArmKinematics:
    """The arm's kinematic chain and collision spheres as plain arrays."""

    X_W_L0: np.ndarray  # (4, 4) pose of the base link in world
    joint_parent_poses: np.ndarray  # (n, 4, 4) F_i: joint frame i in link i-1
    X_L7_T: np.ndarray  # (4, 4) tool point frame in the last link (link n)
    q_lower: np.ndarray  # (n,)
    q_upper: np.ndarray  # (n,)
    sphere_link: np.ndarray  # (S,) int, 1..n: the moving link each sphere rides on
    sphere_center_L: np.ndarray  # (S, 3) centre in that link's frame
    sphere_radius: np.ndarray  # (S,)
    joint_axes: np.ndarray | None = None  # (n, 3) unit axes in the joint frames; None = all +z
    joint_kinds: np.ndarray | None = None  # (n,) REVOLUTE / PRISMATIC; None = all revolute
    joint_names: tuple[str, ...] = ()
    link_bodies: tuple[tuple[str, ...], ...] = ()  # per link 0..n: the robot bodies welded to it
    sphere_body: tuple[str, ...] = ()  # (S,) the body whose collision geometry each sphere covers
    # spheres of the bodies welded to the base (link 0): still, so CHOMP's obstacle cost leaves
    # them out; its self-collision term keeps the moving spheres off them
    base_sphere_center_L0: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    base_sphere_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    base_sphere_body: tuple[str, ...] = ()
    _z_revolute: bool = field(init=False, repr=False, compare=False)
    _motion: tuple[str, ...] = field(init=False, repr=False, compare=False)  # per joint

    def __post_init__(self) -> None:
        n = len(self.joint_parent_poses)
        axes = np.tile([0.0, 0.0, 1.0], (n, 1)) if self.joint_axes is None else self.joint_axes
        kinds = np.zeros(n, dtype=int) if self.joint_kinds is None else self.joint_kinds
        object.__setattr__(self, "joint_axes", np.asarray(axes, dtype=float))
        object.__setattr__(self, "joint_kinds", np.asarray(kinds, dtype=int))
        motion = tuple("prismatic" if kind == PRISMATIC else
                       "z" if np.array_equal(axis, [0.0, 0.0, 1.0]) else "axis"
                       for kind, axis in zip(self.joint_kinds, self.joint_axes))
        object.__setattr__(self, "_motion", motion)
        object.__setattr__(self, "_z_revolute", all(m == "z" for m in motion))

    @property
    def n_joints(self) -> int:
        return len(self.joint_parent_poses)

    def link_poses(self, q: np.ndarray) -> np.ndarray:
        """Poses of links 0..n in world: (B, n+1, 4, 4) for ``q`` of shape (B, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        batch, n = q.shape[0], self.n_joints
        out = np.empty((batch, n + 1, 4, 4))
        out[:, 0] = self.X_W_L0
        c, s = np.cos(q), np.sin(q)
        current = np.broadcast_to(self.X_W_L0, (batch, 4, 4))
        for i in range(n):
            A = current @ self.joint_parent_poses[i]  # (B, 4, 4)
            nxt = A.copy()
            if self._motion[i] == "z":  # A @ Rz(q): only the first two columns change.
                ci, si = c[:, i, None], s[:, i, None]
                nxt[:, :3, 0] = A[:, :3, 0] * ci + A[:, :3, 1] * si
                nxt[:, :3, 1] = -A[:, :3, 0] * si + A[:, :3, 1] * ci
            elif self._motion[i] == "axis":
                nxt[:, :3, :3] = A[:, :3, :3] @ _rotation_about(self.joint_axes[i], c[:, i], s[:, i])
            else:  # prismatic: slide along the axis
                nxt[:, :3, 3] = A[:, :3, 3] + (A[:, :3, :3] @ self.joint_axes[i]) * q[:, i, None]
            out[:, i + 1] = nxt
            current = nxt
        return out

    def tool_poses(self, q: np.ndarray, link_poses: np.ndarray | None = None) -> np.ndarray:
        """Pose of the tool point in world, (B, 4, 4)."""
        poses = self.link_poses(q) if link_poses is None else link_poses
        return poses[:, self.n_joints] @ self.X_L7_T

    def tool_positions(self, q: np.ndarray) -> np.ndarray:
        """Tool point positions, (B, 3)."""
        return self.tool_poses(q)[:, :3, 3]

    def sphere_centers(self, q: np.ndarray, link_poses: np.ndarray | None = None) -> np.ndarray:
        """Collision sphere centres in world, (B, S, 3)."""
        poses = self.link_poses(q) if link_poses is None else link_poses
        return points_on_links(poses, self.sphere_link, self.sphere_center_L)

    def world_axes(self, link_poses: np.ndarray) -> np.ndarray:
        """Unit axis of every joint in world, (B, n, 3) (a joint's axis is fixed in its frame)."""
        if self._z_revolute:
            return link_poses[:, 1:, :3, 2]
        return np.einsum("bnij,nj->bni", link_poses[:, 1:, :3, :3], self.joint_axes)

    def joint_space_gradient(self, link_poses: np.ndarray, suffix_pxv: np.ndarray,
                             suffix_v: np.ndarray) -> np.ndarray:
        """Chain rule from workspace forces to joints, (B, n).

        ``suffix_v[:, j]`` sums the forces ``v`` on every sphere that joint ``j`` moves and
        ``suffix_pxv[:, j]`` their moments ``p × v`` about the world origin: a revolute joint
        gets ``a · (Σ p × v − o × Σ v)``, a prismatic one ``a · Σ v``.
        """
        axes = self.world_axes(link_poses)
        o, v = link_poses[:, 1:, :3, 3], suffix_v
        moment = np.empty_like(suffix_pxv)  # Σ p × v − o × Σ v, written out as CHOMP's hot path
        moment[..., 0] = suffix_pxv[..., 0] - (o[..., 1] * v[..., 2] - o[..., 2] * v[..., 1])
        moment[..., 1] = suffix_pxv[..., 1] - (o[..., 2] * v[..., 0] - o[..., 0] * v[..., 2])
        moment[..., 2] = suffix_pxv[..., 2] - (o[..., 0] * v[..., 1] - o[..., 1] * v[..., 0])
        if not self._z_revolute:
            moment = np.where((self.joint_kinds == PRISMATIC)[None, :, None], v, moment)
        return np.sum(axes * moment, axis=-1)

    def sphere_jacobians(self, link_poses: np.ndarray, centers: np.ndarray) -> np.ndarray:
        """Positional Jacobians of every sphere centre, (B, S, 3, n).

        Column j is ``a_j × (p − o_j)`` (revolute) or ``a_j`` (prismatic) for the joints j that
        move the sphere's link, zero for the others.
        """
        axes = self.world_axes(link_poses)  # (B, n, 3)
        origins = link_poses[:, 1:, :3, 3]  # (B, n, 3)
        rel = centers[:, :, None, :] - origins[:, None, :, :]  # (B, S, n, 3)
        cols = np.cross(np.broadcast_to(axes[:, None], rel.shape), rel)  # (B, S, n, 3)
        prismatic = self.joint_kinds == PRISMATIC
        if prismatic.any():
            cols = np.where(prismatic[None, None, :, None],
                            np.broadcast_to(axes[:, None], rel.shape), cols)
        mask = np.arange(1, self.n_joints + 1)[None, :] <= self.sphere_link[:, None]  # (S, n)
        cols = cols * mask[None, :, :, None]
        return np.swapaxes(cols, 2, 3)

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        q = np.atleast_2d(q)
        return np.all((q >= self.q_lower - tolerance) & (q <= self.q_upper + tolerance), axis=-1)


__all__ = ["PRISMATIC", "REVOLUTE", "ArmKinematics"]
