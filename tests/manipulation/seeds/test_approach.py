"""The goal approach (seeds.goal_approach_m): the pre-goal configuration, the bent seeds, the
evaluation key, and a bad axis."""

import re

import numpy as np
import pytest

from toolbox.manipulation.seeds.approach import bend_to, pre_goal
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.domain import ManipulationDomain

BASE = ('{"seeds": {"n_left": 2, "n_right": 2, "n_waypoints": 24%s},'
        ' "obstacles": {"families": [{"kind": "clutter"}]}}')


def _domain(extra: str = "") -> ManipulationDomain:
    return ManipulationDomain(ManipulationConfig.model_validate_json(BASE % extra), random_seed=3)


def test_bend_keeps_the_ends_and_passes_the_pre_goal_configuration():
    rng = np.random.default_rng(0)
    waypoints = rng.normal(size=(10, 7))
    q_pre = rng.normal(size=7)
    bent = bend_to(waypoints, q_pre)
    np.testing.assert_array_equal(bent[[0, -1]], waypoints[[0, -1]])
    np.testing.assert_allclose(bent[-2], q_pre)
    shift = np.linalg.norm(bent - waypoints, axis=1)
    assert np.all(np.diff(shift[:-1]) >= -1e-12)  # the bend grows toward the goal


def test_seeds_enter_the_goal_along_the_tool_axis():
    plain, approached = _domain(), _domain(', "goal_approach_m": 0.05')
    scene = plain.environment("train", 0, np.random.SeedSequence(4))
    kin = plain._kin
    before, after = plain.seeds(scene), approached.seeds(scene)
    np.testing.assert_array_equal(before.straight.waypoints, after.straight.waypoints)
    q_pre = pre_goal(kin, scene.q_goal, 0.05, np.array([0.0, 0.0, 1.0]))
    assert q_pre is not None
    X_goal, X_pre = kin.tool_poses(np.stack([scene.q_goal, q_pre]))
    np.testing.assert_allclose(X_goal[:3, 3] - X_pre[:3, 3], 0.05 * X_goal[:3, 2], atol=1e-5)
    for old, new in zip(before.library, after.library):
        assert old.action_id == new.action_id
        np.testing.assert_array_equal(new.waypoints[[0, -1]], old.waypoints[[0, -1]])
        np.testing.assert_allclose(new.waypoints[-2], np.clip(q_pre, kin.q_lower, kin.q_upper))
        assert not np.array_equal(new.waypoints, old.waypoints)
    assert plain.evaluation_key() != approached.evaluation_key()
    assert plain.evaluation_key() == _domain(', "goal_approach_m": 0.0').evaluation_key()


def test_a_zero_axis_is_refused():
    with pytest.raises(ValueError, match=re.escape("goal_approach_axis")):
        SeedLibraryConfig(goal_approach_m=0.05, goal_approach_axis=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="goal_approach_m"):
        SeedLibraryConfig(goal_approach_m=-0.1)


def test_an_arm_of_four_joints_is_told_the_goal_approach_needs_six(tmp_path):
    """The toy arm of four joints: the goal approach cannot hold the tool's orientation."""
    from tests.manipulation.toy_robots import write_toy_robots
    from toolbox.domain import ConfigError
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.domain import ManipulationDomain

    urdf, _ = write_toy_robots(tmp_path)
    config = ManipulationConfig.model_validate({
        "robot": {"model": str(urdf), "base_link": "base", "tool_frame": "tool",
                  "held_positions": {"finger_joint": 0.02}, "joints": ["j1", "j2", "j3", "j4"]},
        "start_q_rad": [0.0, 0.0, 0.0, 0.0],
        "seeds": {"n_direct": 2, "n_left": 0, "n_right": 0, "goal_approach_m": 0.05},
        "obstacles": {"families": [{"kind": "clutter"}]}}, context={"base_dir": str(tmp_path)})
    with pytest.raises(ConfigError, match="6 or more planned joints"):
        ManipulationDomain(config, random_seed=0)
