"""The clearance of the arm's collision spheres from a scene's obstacles, per
configuration (signed: negative inside an obstacle), through the broad phase."""

from __future__ import annotations

import numpy as np

from toolbox.manipulation.robot.kinematics import ArmKinematics
from toolbox.manipulation.scene.broad_phase import near_obstacles
from toolbox.manipulation.scene.obstacles import ObstacleSet


def clearance(kin: ArmKinematics, q: np.ndarray, boxes: ObstacleSet,
              link_poses: np.ndarray | None = None,
              centers: np.ndarray | None = None) -> np.ndarray:
    """Smallest sphere-to-box clearance at each configuration, (B,) (``link_poses`` and
    ``centers``: the arm's at ``q`` when the caller has them). Only the sphere–box pairs the
    broad phase cannot rule out are measured; the answer is the dense one, bit for bit."""
    poses = kin.link_poses(np.atleast_2d(q)) if link_poses is None else link_poses
    centers = kin.sphere_centers(None, poses) if centers is None else centers
    return near_obstacles(kin, poses, centers, boxes, -np.inf)[4]


