"""Shared fixtures: the arm's kinematics, a small configuration and a known scene.

The known scene has no random parts: the start with the hand to the left, the target straight
ahead, and one box on the gripper's path along the straight start→goal line (clear of both end
postures), so the straight line collides and a constrained solve has to go around it.
"""

import numpy as np
import pytest

from toolbox.manipulation.scene.obstacles import Box, ObstacleSet
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.plant import build_scene_model
from toolbox.manipulation.scene.procedural import Scene, solve_pregrasp_ik


@pytest.fixture(scope="session")
def kin():
    return arm_kinematics()


@pytest.fixture(scope="session")
def small_config():
    return ManipulationConfig(
        seeds=SeedLibraryConfig(n_left=2, n_right=2, n_waypoints=24),
        optimizer=ChompConfig(max_iterations=40),
    )


def _table_and_target(config):
    sx, sy, sz = config.table.size_m
    table = Box("table", (config.table.center_xy_m[0], config.table.center_xy_m[1], -sz / 2),
                (sx, sy, sz))
    target = Box("target", (0.68, 0.0, 0.06), (0.05, 0.05, 0.12))
    return table, target


@pytest.fixture(scope="session")
def known_scene(kin, small_config):
    """(scene, model): a box sits on the straight line's gripper path, clear of both ends."""
    table, target = _table_and_target(small_config)
    q_start = np.array(small_config.start_q_rad)
    q_start[0] = 1.2  # hand to the left: the straight line swings the arm sideways
    p_goal = np.array([0.68, 0.0, 0.12 + small_config.pregrasp_offset_m])
    free = Scene("test", 0, "known", (table, target), target, q_start, q_start)
    model = build_scene_model(free.to_sdf(), small_config.dense_check_step_rad)
    q_goal, status = solve_pregrasp_ik(model, p_goal, q_start, [q_start], small_config)
    assert q_goal is not None, status
    # a box on the tool's path along the straight line, clear of the start and goal postures
    boxes = None
    for fraction in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8):
        p = kin.sphere_centers((q_start + fraction * (q_goal - q_start))[None])[0, -1]
        candidate = (table, target, Box("obstacle", tuple(float(x) for x in p), (0.1, 0.1, 0.1)))
        ends = np.stack([q_start, q_goal])
        if clearance(kin, ends, ObstacleSet.from_obstacles(candidate[-1:])).min() > 0.03:
            boxes = candidate
            break
    assert boxes is not None, "no place for the known scene's box"
    obstacle = boxes[-1]
    scene = Scene("test", 0, "known", (table, target, obstacle), target, q_start, q_goal,
                  tuple(float(x) for x in p_goal))
    return scene, build_scene_model(scene.to_sdf(), small_config.dense_check_step_rad)
