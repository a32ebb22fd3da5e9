"""Scene generation: deterministic per seed, rejection rules hold, every family samples,
scenes write out as Drake-loadable SDFormat; the config rejects bad input by name."""

import re

import numpy as np
import pytest
from pydantic import ValidationError

from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.scene.config import ObstacleConfig
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT, build_robot_diagram
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.scene.procedural import sample_scene

FAMILIES = ["radial_wall", "door_wall", "wall_end", "cabinet", "clutter"]


def _config(kind):
    return ManipulationConfig.model_validate_json(
        '{"obstacles": {"families": [{"kind": "%s"}]}}' % kind
    )


@pytest.fixture(scope="module")
def scenes():
    config = ManipulationConfig()
    seeds = np.random.SeedSequence(123).spawn(3)
    return config, seeds, [sample_scene(config, "train", i, s) for i, s in enumerate(seeds)]


def test_scene_is_deterministic_per_seed(scenes):
    config, seeds, sampled = scenes
    again, _ = sample_scene(config, "train", 1, seeds[1])
    scene = sampled[1][0]
    assert again.boxes == scene.boxes
    np.testing.assert_array_equal(again.q_goal, scene.q_goal)
    np.testing.assert_array_equal(again.q_start, scene.q_start)
    assert sampled[0][0].boxes != sampled[1][0].boxes


def test_rejection_rules_hold(scenes, kin):
    config, _, sampled = scenes
    rules = config.rejection
    for scene, model in sampled:
        assert model.checker.CheckConfigCollisionFree(scene.q_start)
        assert model.checker.CheckConfigCollisionFree(scene.q_goal)
        assert clearance(kin, scene.q_start, scene.obstacle_set())[0] >= rules.start_clearance_m
        X_WT = kin.tool_poses(scene.q_goal[None])[0]
        np.testing.assert_allclose(X_WT[:3, 3], scene.p_pregrasp_m,
                                   atol=rules.ik_position_tolerance_m + 1e-6)
        # approach axis within tolerance of straight down
        angle = np.arccos(np.clip(-X_WT[2, 2], -1.0, 1.0))
        assert angle <= rules.ik_angle_tolerance_rad + 1e-6
        top = scene.target.center_m[2] + scene.target.size_m[2] / 2
        assert scene.p_pregrasp_m[2] == pytest.approx(top + config.pregrasp_offset_m)
        assert kin.within_limits(scene.q_goal)[0]


@pytest.mark.parametrize("kind", FAMILIES, ids=FAMILIES)
def test_every_family_samples_a_scene(kind):
    scene, _ = sample_scene(_config(kind), "test", 0, np.random.SeedSequence(9))
    assert scene.family == kind
    assert {"table", "target"} <= {b.name for b in scene.boxes}
    assert len(scene.boxes) >= 2 + (kind != "clutter")


def test_scene_sdf_loads_in_drake_with_every_box(scenes):
    scene = scenes[2][0][0]
    sdf = scene.to_sdf()
    assert "package://toolbox_robots/" in sdf
    diagram, arm = build_robot_diagram(sdf)
    plant = diagram.plant()
    world = plant.GetBodyByName("obstacles")
    assert len(plant.GetCollisionGeometriesForBody(world)) == len(scene.boxes)
    assert plant.HasFrameNamed(DEFAULT_ROBOT.tool_frame, arm)


def test_config_rejects_typos_bad_kinds_and_bad_ranges():
    with pytest.raises(ValidationError, match=re.escape("obstacles.families.0.radial_wall.n_clutterr")):
        ManipulationConfig.model_validate_json(
            '{"obstacles": {"families": [{"kind": "radial_wall", "n_clutterr": [0, 1]}]}}')
    with pytest.raises(ValidationError, match="does not match any of the expected tags"):
        ManipulationConfig.model_validate_json('{"obstacles": {"families": [{"kind": "maze"}]}}')
    with pytest.raises(ValidationError, match=re.escape("low <= high")):
        ManipulationConfig.model_validate_json('{"target": {"x_range_m": [0.8, 0.6]}}')
    with pytest.raises(ValidationError, match="greater than or equal to 0"):
        ManipulationConfig.model_validate_json('{"failure_penalty_s": -1.0}')
    with pytest.raises(ValidationError, match="at least one family"):
        ObstacleConfig(families=())
    config = ManipulationConfig.model_validate(
        {"optimizer": {"kind": "kinematic_trajopt", "time_limit_s": 0.3},
         "start_q_rad": [0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]})
    assert config.optimizer.kind == "kinematic_trajopt" and isinstance(config.start_q_rad, tuple)
