"""The OMPL fallback: proven edges, seeded per environment, stopped by a query budget."""

import numpy as np

from toolbox.manipulation.judge.certify import Certifier, certify
from toolbox.manipulation.judge.config import CertificationConfig
from toolbox.manipulation.optimize.config import FallbackConfig
from toolbox.manipulation.optimize.fallback import plan
from toolbox.manipulation.robot.plant import build_scene_model


def _plan(model, scene, kin, seed, config=FallbackConfig()):
    certifier = Certifier(model, CertificationConfig())
    return certifier, plan(certifier, scene.q_start, scene.q_goal, kin.q_lower, kin.q_upper,
                           config, seed=seed)


def test_rrtconnect_plans_around_the_box_with_proven_edges(known_scene, kin):
    scene, model = known_scene
    assert not model.checker.CheckEdgeCollisionFree(scene.q_start, scene.q_goal)
    certifier, result = _plan(model, scene, kin, seed=11)
    assert result.success, result.status
    traj = result.trajectory
    np.testing.assert_allclose(traj[0], scene.q_start)
    np.testing.assert_allclose(traj[-1], scene.q_goal)
    final = certify(certifier, traj)
    assert final.success and final.queries == 0  # every edge was proven while planning
    brute = build_scene_model(scene.to_sdf(), 0.0005).checker
    assert all(brute.CheckEdgeCollisionFree(a, b) for a, b in zip(traj[:-1], traj[1:]))
    assert result.plan_time_s > 0.0 and result.queries > 0
    assert "queries" in result.status and "safety net" not in result.status


def test_the_plan_depends_on_its_seed_only(known_scene, kin):
    scene, model = known_scene
    _, first = _plan(model, scene, kin, seed=11)
    _, other = _plan(model, scene, kin, seed=12)  # the process plans something else between
    _, again = _plan(model, scene, kin, seed=11)
    np.testing.assert_array_equal(first.trajectory, again.trajectory)
    assert first.queries == again.queries and first.status == again.status
    assert other.queries != first.queries or not np.array_equal(other.trajectory, first.trajectory)


def test_the_query_budget_stops_the_planner(known_scene, kin):
    scene, model = known_scene
    _, result = _plan(model, scene, kin, seed=11, config=FallbackConfig(max_queries=1))
    assert not result.success and result.status.startswith("rrtconnect: ")
    assert result.trajectory.shape == (2, 7)
    _, netted = _plan(model, scene, kin, seed=11, config=FallbackConfig(time_limit_s=1e-6))
    assert "safety net fired" in netted.status


def test_a_free_straight_edge_is_the_plan(known_scene, kin):
    scene, _ = known_scene
    free = build_scene_model(None, 0.02)
    certifier = Certifier(free, CertificationConfig())
    result = plan(certifier, scene.q_start, scene.q_goal, kin.q_lower, kin.q_upper,
                  FallbackConfig(), seed=1)
    assert result.success and result.status == "direct edge"
    assert result.trajectory.shape == (2, 7)


def test_rrtconnect_plans_for_an_arm_of_other_than_seven_joints(known_scene):
    from toolbox.manipulation.robot.chain import arm_kinematics
    from toolbox.manipulation.robot.config import RobotConfig

    scene, _ = known_scene
    six = RobotConfig(joints=tuple(f"iiwa_joint_{i}" for i in range(1, 7)))  # joint 7 held at 0
    kin6 = arm_kinematics(six)
    model = build_scene_model(scene.to_sdf(), 0.02, six)
    q_start, q_goal = scene.q_start[:6], scene.q_goal[:6]
    assert kin6.n_joints == 6 and model.checker.CheckConfigCollisionFree(q_start)
    assert model.checker.CheckConfigCollisionFree(q_goal)
    assert not model.checker.CheckEdgeCollisionFree(q_start, q_goal)  # so RRTConnect plans
    certifier = Certifier(model, CertificationConfig())
    result = plan(certifier, q_start, q_goal, kin6.q_lower, kin6.q_upper, FallbackConfig(), seed=11)
    assert result.success and "rrtconnect solved" in result.status, result.status
    assert result.trajectory.shape[1] == 6
    assert certify(certifier, result.trajectory).success


def test_a_goal_in_collision_fails_at_once_not_at_the_safety_net(known_scene, kin):
    """OMPL would wait for a valid goal until the wall clock stops it, spending no query."""
    import dataclasses

    scene, model = known_scene
    inside = None
    rng = np.random.default_rng(0)
    for _ in range(2000):  # a configuration in collision with the scene's box
        q = rng.uniform(kin.q_lower, kin.q_upper)
        if not model.checker.CheckConfigCollisionFree(q):
            inside = q
            break
    assert inside is not None
    blocked = dataclasses.replace(scene, q_goal=inside)
    _, result = _plan(model, blocked, kin, seed=11, config=FallbackConfig(time_limit_s=30.0))
    assert not result.success and result.status == "rrtconnect: the goal is in collision (1 query)"
    assert result.queries == 1 and "safety net" not in result.status
