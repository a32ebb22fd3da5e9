"""The seed library: 30 seeds, ends at start and goal, seed i the same offsets in every scene,
left/right postures real configurations in front of the robot."""

import numpy as np
import pytest

from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.robot.kinematics import elbow_offset_m
from toolbox.manipulation.robot.plant import build_scene_model
from toolbox.manipulation.seeds.library import (
    LEFT_POSTURE,
    RIGHT_POSTURE,
    STRAIGHT_LINE,
    build_library,
    exploration_offsets,
    postures_for_start,
    resample_path,
    seed_ids,
    straight_line,
)


def _scene_pair(kin, rng):
    base = np.array(ManipulationConfig().start_q_rad)
    goals = rng.uniform(kin.q_lower * 0.3, kin.q_upper * 0.3, size=(2, 7))
    return [(base, goals[0]), (base + 0.1, goals[1])]


def test_default_library_has_30_seeds_15_left_15_right(kin):
    config = SeedLibraryConfig()
    ids = seed_ids(config)
    assert len(ids) == 30 and len(set(ids)) == 30 and STRAIGHT_LINE not in ids
    q_start = np.array(ManipulationConfig().start_q_rad)
    q_goal = q_start + 0.5
    seeds = build_library(config, q_start, q_goal, kin.q_lower, kin.q_upper)
    assert [s.action_id for s in seeds] == ids
    assert [s.side for s in seeds] == [1.0] * 15 + [-1.0] * 15
    for seed in seeds:
        assert seed.waypoints.shape == (config.n_waypoints, 7)
        np.testing.assert_array_equal(seed.waypoints[0], q_start)
        np.testing.assert_array_equal(seed.waypoints[-1], q_goal)
        assert np.all(seed.waypoints >= kin.q_lower) and np.all(seed.waypoints <= kin.q_upper)


def test_seed_i_has_the_same_offset_in_every_scene(kin):
    config = SeedLibraryConfig(perturbation_scale_rad=0.2)
    offsets = exploration_offsets(config)
    np.testing.assert_array_equal(offsets, exploration_offsets(config))
    assert offsets.shape == (30, 7)
    for q_start, q_goal in _scene_pair(kin, np.random.default_rng(0)):
        seeds = build_library(config, q_start, q_goal, kin.q_lower, kin.q_upper)
        explore = np.array([s.explore for s in seeds])
        np.testing.assert_allclose(explore - 0.5 * (q_start + q_goal), offsets, atol=1e-12)
    other = exploration_offsets(SeedLibraryConfig(perturbation_scale_rad=0.2, library_seed=1))
    assert not np.allclose(offsets, other)


def test_seed_passes_its_posture_and_exploration_point(kin):
    config = SeedLibraryConfig(n_left=1, n_right=1, n_waypoints=200)
    q_start = np.array(ManipulationConfig().start_q_rad)
    q_goal = q_start + 0.3
    left, right = build_library(config, q_start, q_goal, kin.q_lower, kin.q_upper)
    for seed, posture in ((left, postures_for_start(q_start)[0]),
                          (right, postures_for_start(q_start)[1])):
        np.testing.assert_allclose(seed.vertices, np.stack([q_start, posture, seed.explore, q_goal]))
        # the resampled path passes close to every vertex
        for vertex in seed.vertices:
            assert np.linalg.norm(seed.waypoints - vertex, axis=1).min() < 0.05


def test_straight_line_is_the_no_seed_baseline():
    q_start, q_goal = np.zeros(7), np.linspace(0.1, 0.7, 7)
    line = straight_line(q_start, q_goal, 11)
    assert line.action_id == STRAIGHT_LINE and line.side == 0.0
    np.testing.assert_allclose(line.waypoints[5], 0.5 * q_goal)


def test_resample_path_spaces_points_evenly():
    path = resample_path(np.array([[0.0] * 7, [1.0] + [0.0] * 6, [1.0, 3.0] + [0.0] * 5]), 9)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    np.testing.assert_allclose(steps, 0.5)


@pytest.mark.parametrize("yaw", [-1.0, 0.0, 1.0], ids=["right", "ahead", "left"])
def test_postures_are_free_reachable_and_in_front(kin, yaw):
    q_start = np.array(ManipulationConfig().start_q_rad)
    q_start[0] = yaw
    left, right = postures_for_start(q_start)
    model = build_scene_model(None, 0.02)
    for posture, sign in ((left, 1.0), (right, -1.0)):
        assert kin.within_limits(posture)[0]
        assert model.checker.CheckConfigCollisionFree(posture)
        tool = kin.tool_positions(posture[None])[0]
        heading = np.array([np.cos(yaw), np.sin(yaw)])
        assert tool[:2] @ heading > 0.3, "the hand is in front of the base"
        assert 0.3 < tool[2] < 0.7
        assert sign * elbow_offset_m(kin, posture) > 0.15
    # mirror images of each other through the robot's xz plane at zero yaw
    t_left = kin.tool_positions(LEFT_POSTURE[None])[0]
    t_right = kin.tool_positions(RIGHT_POSTURE[None])[0]
    np.testing.assert_allclose(t_left * [1, -1, 1], t_right, atol=1e-12)
