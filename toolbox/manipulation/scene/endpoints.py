"""The model that answers whether a scene's start and goal are free: the scene's own, or for
a large scene one of only the obstacles that may touch the robot at the start or the goal."""

from __future__ import annotations

import numpy as np

from toolbox.manipulation.scene.procedural import Scene

#: how much nearer than its geometry reaches an obstacle is kept for a link (the checker's
#: obstacles are read from SDFormat text, which rounds a yaw-only box to 6 decimals)
NEAR_MARGIN_M = 1e-3


def check_model(domain, scene: Scene):
    """The checker model that answers whether the start and the goal are free: the scene's own,
    or, for a scene of more than :data:`~toolbox.manipulation.robot.plant.ADDED_SHAPES_MAX`
    obstacles, one with only the obstacles that may touch the robot at the start or the goal.
    Every other obstacle lies farther from each link's origin than any of the link's collision
    geometry reaches (the certifier's bound on it), so the answers (in collision or not, which
    bodies, how deep) are those of the whole scene, for a model of a few obstacles."""
    import dataclasses

    from toolbox.manipulation.robot.motion_bound import arm_motion_bound
    from toolbox.manipulation.robot.plant import ADDED_SHAPES_MAX
    from toolbox.manipulation.scene.obstacles import signed_distance

    if len(scene.boxes) <= ADDED_SHAPES_MAX:
        return domain.scene_model(scene)
    kin = domain._kin
    reach = np.full(kin.n_joints + 1, -np.inf)  # per link: how far its geometry reaches
    for link, points, radius in arm_motion_bound(domain.config.robot).support:
        reach[link] = max(reach[link], float(np.linalg.norm(points, axis=1).max()) + radius)
    links = np.flatnonzero(np.isfinite(reach))
    poses = kin.link_poses(np.stack([scene.q_start, scene.q_goal]))
    d = signed_distance(poses[:, links][..., :3, 3], scene.obstacle_set())[0]  # (2, links, obstacles)
    near = np.any(d <= reach[links][None, :, None] + NEAR_MARGIN_M, axis=(0, 1))
    return domain.scene_model(dataclasses.replace(
        scene, boxes=tuple(b for b, keep in zip(scene.boxes, near) if keep)))


