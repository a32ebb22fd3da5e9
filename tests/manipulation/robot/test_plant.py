"""The arm model: loads through the PackageMap, iiwa14 limits, numpy FK equals Drake's."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import PackageMap

from toolbox.manipulation.scene.obstacles import Box, ObstacleSet, signed_distance, signed_distance_gradient
from toolbox.manipulation.optimize.chomp import obstacle_gradient
from toolbox.manipulation.robot.plant import (
    ROBOTS_DIR,
    DEFAULT_ROBOT,
    add_toolbox_packages,
    build_robot_diagram,
    resolve_arm_path,
)

IIWA14_LIMITS = np.array([2.967, 2.094, 2.967, 2.094, 2.967, 2.094, 3.054])


def test_package_map_finds_the_repo_robots_folder():
    package_map = add_toolbox_packages(PackageMap())
    assert package_map.Contains("toolbox_robots")
    assert package_map.GetPath("toolbox_robots").rstrip("/") == str(ROBOTS_DIR)
    assert resolve_arm_path().is_file()
    shipped = Path(__file__).resolve().parents[3] / "robots" / "package.xml"
    assert (ROBOTS_DIR / "package.xml").read_bytes() == shipped.read_bytes()


def test_arm_loads_with_iiwa14_limits_and_gripper():
    diagram, arm = build_robot_diagram(None)
    plant = diagram.plant()
    assert plant.num_positions() == 7
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), IIWA14_LIMITS, atol=1e-3)
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), -IIWA14_LIMITS, atol=1e-3)
    assert plant.HasFrameNamed(DEFAULT_ROBOT.tool_frame, arm)
    # the gripper's fingers are collision geometry
    assert len(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("gripper_base", arm))) == 3


def test_numpy_forward_kinematics_matches_drake(kin):
    diagram, arm = build_robot_diagram(None)
    plant = diagram.plant()
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    qs = rng.uniform(kin.q_lower, kin.q_upper, size=(10, 7))
    poses = kin.link_poses(qs)
    tools = kin.tool_poses(qs)
    for q, pose, tool in zip(qs, poses, tools):
        plant.SetPositions(context, arm, q)
        for i in range(8):
            X = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"iiwa_link_{i}", arm))
            np.testing.assert_allclose(pose[i], X.GetAsMatrix4(), atol=1e-12)
        X_WT = plant.CalcRelativeTransform(context, plant.world_frame(),
                                           plant.GetFrameByName(DEFAULT_ROBOT.tool_frame, arm))
        np.testing.assert_allclose(tool, X_WT.GetAsMatrix4(), atol=1e-12)


def test_sphere_jacobians_match_finite_differences(kin):
    q = np.random.default_rng(1).uniform(-1.0, 1.0, size=(2, 7))
    poses = kin.link_poses(q)
    J = kin.sphere_jacobians(poses, kin.sphere_centers(q, poses))
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = 1e-6
        numeric = (kin.sphere_centers(q + dq) - kin.sphere_centers(q - dq)) / 2e-6
        np.testing.assert_allclose(J[..., j], numeric, atol=1e-7)


def test_box_distance_and_gradients():
    boxes = ObstacleSet.from_obstacles([Box("a", (0.5, 0.0, 0.2), (0.2, 0.4, 0.1), 0.4),
                               Box("b", (0.0, 0.6, 0.3), (0.1, 0.1, 0.6), -1.0)])
    # inside, outside along a face, outside at a corner
    d, g = signed_distance(np.array([[0.5, 0.0, 0.2], [0.5, 0.0, 0.5], [1.0, 1.0, 1.0]]),
                           boxes, with_gradient=True)
    assert d[0, 0] == pytest.approx(-0.05)
    assert d[1, 0] == pytest.approx(0.25)
    np.testing.assert_allclose(g[1, 0], [0.0, 0.0, 1.0], atol=1e-12)
    points = np.random.default_rng(2).uniform(-0.5, 1.0, size=(50, 3))
    idx = np.zeros(50, dtype=int)
    sparse = signed_distance_gradient(points, boxes, idx)
    np.testing.assert_allclose(sparse, signed_distance(points, boxes, True)[1][:, 0], atol=1e-12)
    for axis in range(3):
        dp = np.zeros(3)
        dp[axis] = 1e-7
        numeric = (signed_distance(points + dp, boxes)[0] - signed_distance(points - dp, boxes)[0]) / 2e-7
        np.testing.assert_allclose(signed_distance(points, boxes, True)[1][..., axis], numeric,
                                   atol=1e-5)


def test_chomp_obstacle_gradient_matches_finite_differences(kin, known_scene):
    scene, _ = known_scene
    boxes = scene.obstacle_set()
    q = np.random.default_rng(3).uniform(-1.0, 1.0, size=(3, 7))
    grad, _, _ = obstacle_gradient(kin, q, boxes, 0.3)
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = 1e-6
        numeric = (obstacle_gradient(kin, q + dq, boxes, 0.3)[1]
                   - obstacle_gradient(kin, q - dq, boxes, 0.3)[1]) / 2e-6
        np.testing.assert_allclose(grad[:, j], numeric, atol=1e-6)


def test_arm_and_scene_go_into_a_builder_of_ones_own(known_scene):
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from toolbox.manipulation.robot.plant import add_arm_and_scene

    scene, _ = known_scene
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    arm = add_arm_and_scene(plant, scene.to_sdf())
    plant.Finalize()
    builder.Build()
    assert plant.num_positions(arm) == 7
    assert scene_graph.model_inspector().num_geometries() > len(scene.boxes)
