"""Any arm from a URDF or SDFormat file: the numpy kinematics, CHOMP's spheres and the
certificate's motion bound, checked against the Drake plant for every robot the tests know
(the shipped iiwa14, the iiwa with a held joint, two toy arms written here, and the
MotionBenchMaker Panda when it has been fetched)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.geometry import Box as BoxShape
from pydrake.geometry import Capsule, Cylinder, Sphere

from tests.manipulation.toy_robots import write_toy_robots
from toolbox.domain import ConfigError
from toolbox.manipulation.robot.motion_bound import arm_motion_bound
from toolbox.manipulation.robot.chain import Chain
from toolbox.manipulation.optimize.chomp import obstacle_gradient
from toolbox.manipulation.scene.obstacles import Box, ObstacleSet
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.plant import build_robot_diagram
from toolbox.manipulation.robot.config import RobotConfig


def _panda() -> RobotConfig | None:
    try:
        from toolbox.datasets import dataset_path

        dataset_path("motionbenchmaker")
    except Exception:  # not fetched on this machine: the Panda cases are skipped
        return None
    return RobotConfig(model="dataset://motionbenchmaker/panda/panda.urdf",
                       packages={"meshes": "dataset://motionbenchmaker/panda/meshes"},
                       base_link="panda_link0", tool_frame=None)


@pytest.fixture(scope="module")
def robots(tmp_path_factory) -> dict[str, RobotConfig]:
    folder = tmp_path_factory.mktemp("robots")
    urdf, sdf = write_toy_robots(folder)
    out = {
        "iiwa14": RobotConfig(),
        "iiwa14 joint 7 held": RobotConfig(joints=tuple(f"iiwa_joint_{i}" for i in range(1, 7)),
                                           held_positions={"iiwa_joint_7": 0.7}),
        "toy urdf": RobotConfig(model=str(urdf), base_link="base", tool_frame="tool",
                                base_pose=(0.1, -0.2, 0.3, 0.0, 0.0, 0.4),
                                held_positions={"finger_joint": 0.02},
                                joints=("j1", "j2", "j3", "j4")),
        "toy sdf": RobotConfig(model=str(sdf), base_link="base", tool_frame=None),
    }
    panda = _panda()
    if panda is not None:
        out["panda"] = panda
    return out


NAMES = ["iiwa14", "iiwa14 joint 7 held", "toy urdf", "toy sdf", "panda"]


def _robot(robots, name) -> RobotConfig:
    if name not in robots:
        pytest.skip(f"{name}: not fetched (python -m toolbox.datasets fetch motionbenchmaker)")
    return robots[name]


@pytest.mark.parametrize("name", NAMES)
def test_numpy_kinematics_match_the_plant(robots, name):
    robot = _robot(robots, name)
    kin = arm_kinematics(robot)
    diagram, arm = build_robot_diagram(None, robot)
    plant = diagram.plant()
    chain = Chain(plant, arm, robot)
    assert plant.num_positions() == kin.n_joints == len(chain.joints)
    context = plant.CreateDefaultContext()
    q = np.random.default_rng(0).uniform(kin.q_lower, kin.q_upper, size=(6, kin.n_joints))
    poses, tools = kin.link_poses(q), kin.tool_poses(q)
    centers = kin.sphere_centers(q, poses)
    for b in range(len(q)):
        plant.SetPositions(context, q[b])
        for k in range(kin.n_joints + 1):
            X = plant.CalcRelativeTransform(context, plant.world_frame(), chain.link_frame(k))
            np.testing.assert_allclose(poses[b, k], X.GetAsMatrix4(), atol=1e-9)
        link = kin.sphere_link
        for s in range(len(link)):
            X = plant.CalcRelativeTransform(context, plant.world_frame(), chain.link_frame(link[s]))
            np.testing.assert_allclose(centers[b, s], X.multiply(kin.sphere_center_L[s]), atol=1e-9)
        tool = diagram.plant().CalcRelativeTransform(
            context, plant.world_frame(), _tool(plant, arm, robot))
        np.testing.assert_allclose(tools[b], tool.GetAsMatrix4(), atol=1e-9)


def _tool(plant, arm, robot):
    from toolbox.manipulation.robot.plant import tool_frame

    return tool_frame(plant, arm, robot)


@pytest.mark.parametrize("name", NAMES)
def test_jacobians_and_chomp_gradient_match_finite_differences(robots, name):
    kin = arm_kinematics(_robot(robots, name))
    rng = np.random.default_rng(1)
    mid = 0.5 * (kin.q_lower + kin.q_upper)
    q = mid + 0.3 * rng.uniform(-1, 1, size=(2, kin.n_joints)) * (kin.q_upper - kin.q_lower) / 2
    poses = kin.link_poses(q)
    J = kin.sphere_jacobians(poses, kin.sphere_centers(q, poses))
    boxes = ObstacleSet.from_obstacles([Box("a", (0.3, 0.1, 0.3), (0.2, 0.3, 0.4), 0.3),
                               Box("b", (0.0, -0.3, 0.5), (0.3, 0.1, 0.5), -0.5)])
    grad, _, _ = obstacle_gradient(kin, q, boxes, 0.5)
    for j in range(kin.n_joints):
        dq = np.zeros(kin.n_joints)
        dq[j] = 1e-6
        numeric = (kin.sphere_centers(q + dq) - kin.sphere_centers(q - dq)) / 2e-6
        np.testing.assert_allclose(J[..., j], numeric, atol=1e-7)
        cost = (obstacle_gradient(kin, q + dq, boxes, 0.5)[1]
                - obstacle_gradient(kin, q - dq, boxes, 0.5)[1]) / 2e-6
        np.testing.assert_allclose(grad[:, j], cost, atol=1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_tool_jacobian_and_pre_goal_for_every_robot(robots, name):
    """The tool's geometric Jacobian against finite differences of the tool pose, and the
    goal approach's pre-goal configuration: the goal's tool pose backed out along the axis."""
    from toolbox.manipulation.seeds.approach import _rotation_error, pre_goal, tool_jacobian

    kin = arm_kinematics(_robot(robots, name))
    mid = 0.5 * (kin.q_lower + kin.q_upper)
    q = mid + 0.3 * np.random.default_rng(2).uniform(-1, 1, kin.n_joints) * (kin.q_upper - mid)
    J = tool_jacobian(kin, q)
    X = kin.tool_poses(q[None])[0]
    for j in range(kin.n_joints):
        dq = np.zeros(kin.n_joints)
        dq[j] = 1e-6
        Xp = kin.tool_poses((q + dq)[None])[0]
        np.testing.assert_allclose(J[:3, j], (Xp[:3, 3] - X[:3, 3]) / 1e-6, atol=1e-5)
        np.testing.assert_allclose(J[3:, j], _rotation_error(Xp[:3, :3], X[:3, :3]) / 1e-6,
                                   atol=1e-5)
    axis = np.array([0.0, 0.0, 1.0]) if kin.n_joints >= 6 else None
    if axis is None:  # an arm of fewer than six joints cannot hold the orientation: no pose
        assert pre_goal(kin, q, 0.05, np.array([0.0, 0.0, 1.0])) is None
        return
    q_pre = pre_goal(kin, q, 0.05, axis)
    assert q_pre is not None and np.all(kin.within_limits(q_pre))
    X_pre = kin.tool_poses(q_pre[None])[0]
    np.testing.assert_allclose(X_pre[:3, 3], X[:3, 3] - 0.05 * X[:3, 2], atol=1e-5)
    np.testing.assert_allclose(X_pre[:3, :3], X[:3, :3], atol=1e-5)


def _surface_points(shape, rng, n=400) -> np.ndarray:
    """Points on the surface of a shape, in its own frame."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if isinstance(shape, Sphere):
        return shape.radius() * u
    if isinstance(shape, BoxShape):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        p = rng.uniform(-1, 1, size=(n, 3))
        face = rng.integers(0, 3, n)
        p[np.arange(n), face] = np.sign(p[np.arange(n), face])
        return p * half
    if isinstance(shape, (Capsule, Cylinder)):
        r, h = shape.radius(), 0.5 * shape.length()
        angle = rng.uniform(0, 2 * np.pi, n)
        z = rng.uniform(-h, h, n)
        side = np.stack([r * np.cos(angle), r * np.sin(angle), z], axis=1)
        if isinstance(shape, Capsule):
            caps = r * u + np.where(u[:, 2:] > 0, h, -h) * np.array([0, 0, 1.0])
        else:
            rad = r * np.sqrt(rng.uniform(0, 1, n))
            caps = np.stack([rad * np.cos(angle), rad * np.sin(angle), np.where(z > 0, h, -h)], 1)
        return np.vstack([side, caps])
    hull = shape.GetConvexHull()  # meshes: their hull's vertices
    return np.array([hull.vertex(i) for i in range(hull.num_vertices())])


@pytest.mark.parametrize("name", NAMES)
def test_spheres_cover_every_collision_geometry(robots, name):
    robot = _robot(robots, name)  # none of them names a spherized model (its spheres are given)
    kin = arm_kinematics(robot)
    diagram, arm = build_robot_diagram(None, robot)
    plant, inspector = diagram.plant(), diagram.scene_graph().model_inspector()
    chain = Chain(plant, arm, robot)
    rng = np.random.default_rng(2)
    for index in plant.GetBodyIndices(arm):
        k = chain.link_of[int(index)]
        body = plant.get_body(index)
        X_LB = chain.X_link_body(k, body)
        # the base's spheres (link 0) are the self-collision term's, the others CHOMP's
        centers, radii = ((kin.base_sphere_center_L0, kin.base_sphere_radius) if k == 0 else
                          (kin.sphere_center_L[kin.sphere_link == k],
                           kin.sphere_radius[kin.sphere_link == k]))
        for geometry in plant.GetCollisionGeometriesForBody(body):
            X = X_LB @ inspector.GetPoseInFrame(geometry).GetAsMatrix4()
            points = _surface_points(inspector.GetShape(geometry), rng) @ X[:3, :3].T + X[:3, 3]
            d = np.linalg.norm(points[:, None] - centers[None], axis=2)
            inside = (d <= radii[None] + 1e-9).any(axis=1)
            assert inside.all(), f"{body.name()}: {np.count_nonzero(~inside)} points uncovered"


@pytest.mark.parametrize("name", NAMES)
def test_motion_bound_holds_along_random_edges(robots, name):
    """No point of any link moves farther than the bound along a straight edge."""
    robot = _robot(robots, name)
    kin, bound = arm_kinematics(robot), arm_motion_bound(robot)
    rng = np.random.default_rng(3)
    for _ in range(20):
        qa = rng.uniform(kin.q_lower, kin.q_upper)
        qb = np.clip(qa + rng.normal(0, 0.3, kin.n_joints), kin.q_lower, kin.q_upper)
        ts = np.linspace(0, 1, 21)
        qs = qa + ts[:, None] * (qb - qa)
        poses = kin.link_poses(qs)
        L = bound.env @ np.abs(qb - qa)
        for link, points, radius in bound.support:
            if link == 0:
                continue
            world = np.einsum("tij,pj->tpi", poses[:, link, :3, :3], points) + poses[:, link, None, :3, 3]
            moved = np.linalg.norm(world - world[:1], axis=2).max(axis=1)
            assert np.all(moved <= ts * L[link] + 1e-9)


def test_bad_robot_input_names_the_key(robots, tmp_path):
    urdf = robots["toy urdf"].model
    cases = [
        (RobotConfig(model=urdf, base_link="nope", tool_frame=None), ("robot", "base_link")),
        (RobotConfig(model=urdf, base_link="base", joints=("j1", "jx"), tool_frame=None),
         ("robot", "joints")),
        (RobotConfig(model=urdf, base_link="base", tool_frame="nowhere"), ("robot", "tool_frame")),
        (RobotConfig(model=urdf, base_link="base", joints=("j1", "finger_joint", "j4"),
                     tool_frame=None), ("robot", "joints")),  # not base to tip
        (RobotConfig(model=urdf, base_link="base", tool_frame=None,
                     velocity_limits_rad_s=(1.0, 2.0)), ("robot", "velocity_limits_rad_s")),
    ]
    for robot, loc in cases:
        with pytest.raises(ConfigError) as error:
            arm_kinematics(robot)
        assert error.value.loc == loc, (robot, str(error.value))
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ConfigError) as error:
        arm_kinematics(RobotConfig(model=str(broken), base_link=None, tool_frame=None))
    assert error.value.loc == ("robot", "model")


def test_disabled_collision_pairs_are_filtered_and_checked(robots):
    from toolbox.manipulation.robot.plant import build_scene_model

    base = robots["toy urdf"]
    model = build_scene_model(None, 0.02, base.model_copy(
        update={"disable_collisions": (("l1", "l2"),)}))
    plant = model.plant
    l1, l2 = (plant.GetBodyByName(n, model.arm) for n in ("l1", "l2"))
    assert model.checker.IsCollisionFilteredBetween(l1, l2)
    assert not model.checker.IsCollisionFilteredBetween(l1, plant.GetBodyByName("l4", model.arm))
    with pytest.raises(ConfigError) as error:
        build_scene_model(None, 0.02, base.model_copy(
            update={"disable_collisions": (("l1", "l2"), ("l1", "nope"))}))
    assert error.value.loc == ("robot", "disable_collisions", 1)


def test_limit_overrides_reach_the_plant(robots):
    base = robots["toy urdf"]
    robot = base.model_copy(update={"velocity_limits_rad_s": (0.5, 0.6, 0.7, 0.8),
                                    "position_upper_rad": (1.0, 1.1, 1.2, 0.1)})
    diagram, _ = build_robot_diagram(None, robot)
    plant = diagram.plant()
    np.testing.assert_allclose(plant.GetVelocityUpperLimits(), [0.5, 0.6, 0.7, 0.8])
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), [1.0, 1.1, 1.2, 0.1])
    np.testing.assert_allclose(arm_kinematics(robot).q_upper, [1.0, 1.1, 1.2, 0.1])


@pytest.mark.parametrize("name", ["iiwa14 joint 7 held", "panda"])
def test_postures_are_computed_for_a_robot_that_names_none(robots, name):
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.seeds.config import SeedLibraryConfig
    from toolbox.manipulation.seeds.postures import seed_postures
    from toolbox.manipulation.robot.kinematics import elbow_offset_m
    from toolbox.manipulation.seeds.postures import ELBOW_FRACTION

    robot = _robot(robots, name)
    kin = arm_kinematics(robot)
    extra = {"start_q_rad": (0.0, -0.3, 0.0, -1.9, 0.0, 1.2)} if kin.n_joints == 6 else {}
    config = ManipulationConfig(robot=robot, seeds=SeedLibraryConfig(n_left=1, n_right=1), **extra)
    left, right = seed_postures(config, kin)
    reference = np.array(extra["start_q_rad"]) if extra else 0.5 * (kin.q_lower + kin.q_upper)
    poses = kin.link_poses(reference[None])[0]
    offset = ELBOW_FRACTION * np.linalg.norm(poses[6, :3, 3] - poses[2, :3, 3])
    assert elbow_offset_m(kin, left) == pytest.approx(offset, abs=5e-3)
    assert elbow_offset_m(kin, right) == pytest.approx(-offset, abs=5e-3)
    assert kin.within_limits(np.stack([left, right])).all()
    again = seed_postures(config, kin)
    assert np.array_equal(again[0], left) and np.array_equal(again[1], right)
    named = config.model_copy(update={"seeds": config.seeds.model_copy(
        update={"left_posture_rad": tuple(reference)})})
    assert np.array_equal(seed_postures(named, kin)[0], reference)  # a named one is kept


def test_a_robot_without_an_elbow_is_told_to_name_its_postures(robots):
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.seeds.config import SeedLibraryConfig
    from toolbox.manipulation.seeds.postures import seed_postures

    robot = robots["toy urdf"]
    kin = arm_kinematics(robot)
    config = ManipulationConfig(robot=robot, start_q_rad=(0.0,) * kin.n_joints,
                                seeds=SeedLibraryConfig(n_left=0, n_right=2))
    with pytest.raises(ConfigError, match=re.escape("give seeds.right_posture_rad")) as error:
        seed_postures(config, kin)
    assert error.value.loc == ("seeds", "n_right")
    direct = config.model_copy(update={"seeds": SeedLibraryConfig(n_left=0, n_right=0, n_direct=2)})
    assert seed_postures(direct, kin) == (None, None)


def test_computed_postures_survive_a_json_round_trip_and_turn_with_the_start(robots):
    """A worker re-validates the config from JSON: it must compute the same postures; and a
    posture found at the reference's yaw is the one the seeds get at that start yaw."""
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.seeds.config import SeedLibraryConfig
    from toolbox.manipulation.seeds.postures import seed_postures
    from toolbox.manipulation.seeds.postures import computed_postures
    from toolbox.manipulation.seeds.library import postures_for_start

    robot = robots["iiwa14 joint 7 held"]
    kin = arm_kinematics(robot)
    start = (1.0, -0.3, 0.0, -1.9, 0.0, 1.2)
    config = ManipulationConfig(robot=robot, start_q_rad=start,
                                seeds=SeedLibraryConfig(n_left=1, n_right=1))
    postures = seed_postures(config, kin)
    again = seed_postures(ManipulationConfig.model_validate_json(config.model_dump_json()), kin)
    assert all(np.array_equal(a, b) for a, b in zip(postures, again))
    turned = postures_for_start(np.array(start), postures)
    solved = computed_postures(kin, np.array(start))
    for a, b in zip(turned, solved):
        np.testing.assert_allclose(a, b, atol=1e-12)
    only_right = config.model_copy(update={"seeds": SeedLibraryConfig(n_left=0, n_right=1)})
    left, right = seed_postures(only_right, kin)
    assert left is None and np.array_equal(right, postures[1])
