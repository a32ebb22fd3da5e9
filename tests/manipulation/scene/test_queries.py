"""A query's scene from a Drake diagram: the obstacles are read back from its scene graph,
the robot must be the model's, the start and goal are checked."""

from __future__ import annotations

import numpy as np
import pytest

from tests.manipulation.toy_robots import write_toy_robots
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.scene.obstacles import signed_distance
from toolbox.manipulation.robot.plant import build_robot_diagram
from toolbox.manipulation.robot.config import RobotConfig


def test_a_diagram_gives_the_scene_its_obstacles_and_plans(known_scene, small_config):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    diagram, _ = build_robot_diagram(scene.to_sdf())
    query = domain.query_environment(diagram=diagram, start=scene.q_start, goal=scene.q_goal)
    assert len(query.boxes) == len(scene.boxes)
    points = np.random.default_rng(0).uniform([0, -0.6, -0.1], [1.2, 0.6, 1.2], size=(400, 3))
    d_query = np.sort(signed_distance(points, query.obstacle_set())[0], axis=1)
    d_scene = np.sort(signed_distance(points, scene.obstacle_set())[0], axis=1)
    np.testing.assert_allclose(d_query, d_scene, atol=2e-6)  # the SDF text keeps 6 decimals
    evaluation = domain.evaluate(query, ["straight_line"])[0]
    assert evaluation.arrays["trajectory"].shape[1] == 7
    with pytest.raises(ValueError, match="'goal' parameter must be 7 finite"):
        domain.query_environment(diagram=diagram, start=scene.q_start, goal=None)
    far = scene.q_goal.copy()
    far[1] = 9.0
    with pytest.raises(ValueError, match="'goal' parameter is outside the joint limits"):
        domain.query_environment(diagram=diagram, start=scene.q_start, goal=far)


def test_a_diagram_with_another_robot_is_refused(small_config, tmp_path):
    urdf, _ = write_toy_robots(tmp_path)
    diagram, _ = build_robot_diagram(None, RobotConfig(model=str(urdf), base_link="base",
                                                       tool_frame=None))
    domain = ManipulationDomain(small_config, random_seed=0)
    with pytest.raises(ValueError, match="robot does not match the model's: it has no joint 'iiwa_joint_1'"):
        domain.query_environment(diagram=diagram, start=np.zeros(7), goal=np.zeros(7))


def test_a_scene_file_is_a_query_with_a_start_and_a_goal(known_scene, small_config, tmp_path):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    path = tmp_path / "scene.sdf"
    path.write_text(scene.to_sdf())
    query = domain.query_environment([str(path)], scene.q_start, scene.q_goal)
    points = np.random.default_rng(1).uniform([0, -0.6, -0.1], [1.2, 0.6, 1.2], size=(300, 3))
    np.testing.assert_allclose(np.sort(signed_distance(points, query.obstacle_set())[0], axis=1),
                               np.sort(signed_distance(points, scene.obstacle_set())[0], axis=1),
                               atol=2e-6)
    with pytest.raises(ValueError, match="give both 'start' and 'goal'"):
        domain.query_environment([str(path)], scene.q_start, None)
    with pytest.raises(ValueError, match="does not exist"):
        domain.query_environment([str(tmp_path / "nowhere.sdf")], scene.q_start, scene.q_goal)
    checker = domain.scene_model(query).checker
    inside = next(q for q in (scene.q_start + f * (scene.q_goal - scene.q_start)
                              for f in np.linspace(0.1, 0.9, 17))
                  if not checker.CheckConfigCollisionFree(q))  # the box on the straight line
    with pytest.raises(ValueError, match="'start' configuration is in collision"):
        domain.query_environment([str(path)], inside, scene.q_goal)
