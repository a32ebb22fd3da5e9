"""Batched forward kinematics of the arm in numpy (no Drake at call time).

The fixed transforms, joint limits and collision spheres are read once from the Drake plant
(:func:`toolbox.manipulation.robot.arm_kinematics`) into an :class:`ArmKinematics`, plain
arrays that pickle. A test checks the link poses and sphere centres against the plant.

Every joint of the arm is revolute about the z axis of its child frame (as in the iiwa
URDF), so link ``i``'s pose is ``X_W_L(i-1) @ F_i @ Rz(q_i)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_JOINTS = 7


@dataclass(frozen=True)
class ArmKinematics:
    """The arm's kinematic chain and collision spheres as plain arrays."""

    X_W_L0: np.ndarray  # (4, 4) pose of the base link in world
    joint_parent_poses: np.ndarray  # (7, 4, 4) F_i: joint frame i in link i-1
    X_L7_T: np.ndarray  # (4, 4) tool centre point (between the fingertips) in link 7
    q_lower: np.ndarray  # (7,)
    q_upper: np.ndarray  # (7,)
    sphere_link: np.ndarray  # (S,) int, 1..7: the moving link each sphere rides on
    sphere_center_L: np.ndarray  # (S, 3) centre in that link's frame
    sphere_radius: np.ndarray  # (S,)

    def link_poses(self, q: np.ndarray) -> np.ndarray:
        """Poses of links 0..7 in world: (B, 8, 4, 4) for ``q`` of shape (B, 7)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        batch = q.shape[0]
        out = np.empty((batch, N_JOINTS + 1, 4, 4))
        out[:, 0] = self.X_W_L0
        c, s = np.cos(q), np.sin(q)
        current = np.broadcast_to(self.X_W_L0, (batch, 4, 4))
        for i in range(N_JOINTS):
            A = current @ self.joint_parent_poses[i]  # (B, 4, 4)
            # A @ Rz(q): only the first two columns change.
            nxt = A.copy()
            ci, si = c[:, i, None], s[:, i, None]
            nxt[:, :3, 0] = A[:, :3, 0] * ci + A[:, :3, 1] * si
            nxt[:, :3, 1] = -A[:, :3, 0] * si + A[:, :3, 1] * ci
            out[:, i + 1] = nxt
            current = nxt
        return out

    def tool_poses(self, q: np.ndarray, link_poses: np.ndarray | None = None) -> np.ndarray:
        """Pose of the tool centre point in world, (B, 4, 4)."""
        poses = self.link_poses(q) if link_poses is None else link_poses
        return poses[:, N_JOINTS] @ self.X_L7_T

    def tool_positions(self, q: np.ndarray) -> np.ndarray:
        """Tool centre point positions, (B, 3)."""
        return self.tool_poses(q)[:, :3, 3]

    def sphere_centers(self, q: np.ndarray, link_poses: np.ndarray | None = None) -> np.ndarray:
        """Collision sphere centres in world, (B, S, 3)."""
        poses = self.link_poses(q) if link_poses is None else link_poses
        X = poses[:, self.sphere_link]  # (B, S, 4, 4)
        c = self.sphere_center_L
        return (X[:, :, :3, 0] * c[:, 0:1] + X[:, :, :3, 1] * c[:, 1:2]
                + X[:, :, :3, 2] * c[:, 2:3] + X[:, :, :3, 3])

    def sphere_jacobians(
        self, link_poses: np.ndarray, centers: np.ndarray
    ) -> np.ndarray:
        """Positional Jacobians of every sphere centre, (B, S, 3, 7).

        Column j is ``z_j × (p − o_j)`` for the joints j that move the sphere's link.
        """
        axes = link_poses[:, 1:, :3, 2]  # (B, 7, 3) world z axis of joint j (child frame)
        origins = link_poses[:, 1:, :3, 3]  # (B, 7, 3)
        rel = centers[:, :, None, :] - origins[:, None, :, :]  # (B, S, 7, 3)
        cols = np.cross(np.broadcast_to(axes[:, None], rel.shape), rel)  # (B, S, 7, 3)
        mask = (np.arange(1, N_JOINTS + 1)[None, :] <= self.sphere_link[:, None])  # (S, 7)
        cols = cols * mask[None, :, :, None]
        return np.swapaxes(cols, 2, 3)

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        q = np.atleast_2d(q)
        return np.all((q >= self.q_lower - tolerance) & (q <= self.q_upper + tolerance), axis=-1)
