"""Both optimizers on the known scene, the sampled dense check, execution time.

Known answer (Drake style): the straight line hits the box; a constrained solve from the same
seed avoids it, and the certificate confirms it.
"""

import numpy as np
import pytest

from toolbox.manipulation.optimize import chomp, trajopt
from toolbox.manipulation.judge.certify import certify
from toolbox.manipulation.judge.collision import dense_check, execution_time_s
from toolbox.manipulation.optimize.config import ChompConfig, KinematicTrajoptConfig
from toolbox.manipulation.seeds.library import straight_line


@pytest.fixture(scope="module")
def line(known_scene, small_config):
    scene, _ = known_scene
    return straight_line(scene.q_start, scene.q_goal, small_config.seeds.n_waypoints)


def _assert_physical(trajectory, scene, kin, model):
    np.testing.assert_allclose(trajectory[0], scene.q_start, atol=1e-6)
    np.testing.assert_allclose(trajectory[-1], scene.q_goal, atol=1e-6)
    assert np.all(trajectory >= kin.q_lower) and np.all(trajectory <= kin.q_upper)
    check = certify(model, trajectory)
    assert check.success, check.status


def test_dense_check_catches_the_straight_line(known_scene, line, kin):
    scene, model = known_scene
    check = dense_check(model, line.waypoints, kin.q_lower, kin.q_upper)
    assert not check.collision_free and not check.success
    assert check.first_bad_edge is not None and check.status.startswith("collision on edge")


def test_dense_check_catches_joint_limits_and_passes_a_free_path(known_scene, kin):
    scene, model = known_scene
    still = np.repeat(scene.q_start[None], 3, axis=0)
    assert dense_check(model, still, kin.q_lower, kin.q_upper).success
    beyond = still.copy()
    beyond[1, 6] = kin.q_upper[6] + 0.1
    result = dense_check(model, beyond, kin.q_lower, kin.q_upper)
    assert not result.success and result.status == "joint limits violated"


def test_dense_check_sees_a_collision_between_waypoints(known_scene, line, kin):
    """Two waypoints on either side of the box: both free, the edge between them is not."""
    scene, model = known_scene
    free = [model.checker.CheckConfigCollisionFree(q) for q in line.waypoints]
    first_bad = free.index(False)
    last_bad = len(free) - 1 - free[::-1].index(False)
    hop = np.stack([line.waypoints[first_bad - 1], line.waypoints[last_bad + 1]])
    assert all(model.checker.CheckConfigCollisionFree(q) for q in hop)
    assert not dense_check(model, hop, kin.q_lower, kin.q_upper).success


def test_chomp_avoids_the_box_the_straight_line_hits(known_scene, line, kin):
    scene, model = known_scene
    result = chomp.optimize(line.waypoints, kin, scene.obstacle_set(), ChompConfig(max_iterations=60))
    assert result.trajectory.shape == line.waypoints.shape
    _assert_physical(result.trajectory, scene, kin, model)


def test_chomp_stops_on_iterations_and_names_its_safety_net(known_scene, line, kin):
    scene, _ = known_scene
    budget = chomp.optimize(line.waypoints, kin, scene.obstacle_set(),
                            ChompConfig(max_iterations=3, early_stop=False))
    assert budget.iterations == 3 and budget.status == "iteration limit"
    netted = chomp.optimize(line.waypoints, kin, scene.obstacle_set(),
                            ChompConfig(max_iterations=50, early_stop=False, time_limit_s=1e-9))
    assert netted.iterations == 1 and "safety net fired" in netted.status


def test_kinematic_trajopt_avoids_the_box_the_straight_line_hits(known_scene, line, kin):
    scene, model = known_scene
    config = KinematicTrajoptConfig(max_iterations=300)
    result = trajopt.optimize(line.waypoints, model, config, n_waypoints=40)
    assert result.trajectory.shape == (40, 7)
    assert result.status.startswith("snopt ")
    _assert_physical(result.trajectory, scene, kin, model)


def test_execution_time_is_the_sum_of_largest_joint_changes():
    traj = np.zeros((3, 7))
    traj[1, 0], traj[1, 3] = 0.5, -0.2  # segment 1: largest change 0.5
    traj[2, 0], traj[2, 6] = 0.4, 1.5  # segment 2: largest change 1.5
    assert execution_time_s(traj) == pytest.approx(2.0)
    assert execution_time_s(traj, max_speed_rad_s=2.0) == pytest.approx(1.0)
    assert execution_time_s(traj[:1]) == 0.0


def test_dense_check_edge_order_must_cover_every_edge(known_scene, line, kin):
    _, model = known_scene
    n_edges = len(line.waypoints) - 1
    reordered = dense_check(model, line.waypoints, kin.q_lower, kin.q_upper,
                            edge_order=np.arange(n_edges)[::-1])
    assert not reordered.success
    with pytest.raises(ValueError, match="permutation"):
        dense_check(model, line.waypoints, kin.q_lower, kin.q_upper, edge_order=np.arange(3))


def test_default_optimizer_is_the_measured_winner():
    from toolbox.manipulation.config import ManipulationConfig

    assert ManipulationConfig().optimizer.kind == "chomp"


def test_dense_check_sees_self_collision(kin):
    """A folded posture (found by sampling) collides with itself, with no obstacle around."""
    from toolbox.manipulation.robot.plant import build_scene_model

    model = build_scene_model(None, 0.02)
    folded = np.array([-2.311, 2.06, -2.838, 2.057, -1.209, -0.164, 0.278])
    assert not model.checker.CheckConfigCollisionFree(folded)
    start = np.array([-2.311, 0.3, -2.838, 0.5, -1.209, -0.164, 0.278])
    assert model.checker.CheckConfigCollisionFree(start)
    result = dense_check(model, np.stack([start, folded]), kin.q_lower, kin.q_upper)
    assert not result.success and result.status.startswith("collision")


def test_kinematic_trajopt_names_its_safety_net(known_scene, line, kin):
    """SNOPT ignores its own "Time limit" option; the callback net stops the solve instead."""
    scene, model = known_scene
    result = trajopt.optimize(line.waypoints, model, KinematicTrajoptConfig(time_limit_s=1e-3),
                              n_waypoints=20)
    assert "safety net fired" in result.status and not result.solver_success
    assert result.time_s < 1.0 and result.trajectory.shape == (20, 7)
    np.testing.assert_allclose(result.trajectory[[0, -1]], [scene.q_start, scene.q_goal])


def _hop(known_scene, line, kin, eps):
    """Waypoints of the straight line clear by ``eps`` (CHOMP's spheres) on either side of the
    box: the edge between the middle two cuts through it."""
    scene, _ = known_scene
    from toolbox.manipulation.scene.clearance import clearance

    clear = clearance(kin, line.waypoints, scene.obstacle_set()) >= eps
    a = int(np.argmin(clear)) - 1
    b = len(clear) - int(np.argmin(clear[::-1]))
    return np.stack([line.waypoints[a - 1], line.waypoints[a], line.waypoints[b], line.waypoints[b + 1]])


def test_edge_samples_see_an_edge_through_an_obstacle_and_match_finite_differences(known_scene, line, kin):
    scene, _ = known_scene
    boxes = scene.obstacle_set()
    eps = 0.01
    hop = _hop(known_scene, line, kin, eps)
    start, xi, goal = hop[0], hop[1:-1], hop[-1]
    assert chomp.obstacle_gradient(kin, xi, boxes, eps)[2].min() >= eps  # clear waypoints:
    assert not np.any(chomp.obstacle_gradient(kin, xi, boxes, eps)[0])   # no push at all
    grad, clear, inside, total = chomp._with_edge_samples(kin, start, xi, goal, boxes, eps, 3)
    assert inside < 0 and np.all(clear >= eps) and np.any(grad)

    def cost(x):  # the sampled obstacle cost, each edge's samples weighted like a waypoint
        full = np.vstack([start, x, goal])
        t = np.arange(1, 4) / 4
        inner = (full[:-1, None] * (1 - t)[None, :, None] + full[1:, None] * t[None, :, None])
        q = np.vstack([x, inner.reshape(-1, 7)])
        return chomp.obstacle_gradient(kin, q, boxes, eps)[1].sum() / 4

    for i in range(len(xi)):
        for j in range(7):
            dq = np.zeros_like(xi)
            dq[i, j] = 1e-6
            numeric = (cost(xi + dq) - cost(xi - dq)) / 2e-6
            assert grad[i, j] == pytest.approx(numeric, abs=1e-6)
    assert total == pytest.approx(4 * cost(xi), rel=1e-12) and total > 0  # the stall test's cost


def test_chomp_with_edge_samples_clears_the_edges(known_scene, line, kin):
    scene, model = known_scene
    config = ChompConfig(max_iterations=60, edge_samples=3)
    result = chomp.optimize(line.waypoints, kin, scene.obstacle_set(), config)
    _assert_physical(result.trajectory, scene, kin, model)
    assert result.status == "clear"


def _goal_grazed(scene, kin, gap_m):
    """The known scene with a ball ``gap_m`` above the hand's outermost sphere at the goal."""
    from dataclasses import replace

    from toolbox.manipulation.scene.obstacles import Sphere

    centers = kin.sphere_centers(scene.q_goal[None])[0]
    top = int(np.argmax(centers[:, 2] + kin.sphere_radius))
    p = centers[top] + np.array([0.0, 0.0, kin.sphere_radius[top] + gap_m + 0.03])
    return replace(scene, boxes=scene.boxes + (Sphere("grazer", tuple(float(x) for x in p), 0.03),))


def test_early_stop_ends_lets_a_run_whose_goal_grazes_an_obstacle_stop(known_scene, line, kin):
    """The goal sits 4 mm from a ball and the run is asked for 50 mm: the samples beside the goal
    can never have it, so the run spends its whole budget; with early_stop_ends it asks for
    2 mm and stops once it has it."""
    scene, _ = known_scene
    grazed = _goal_grazed(scene, kin, 0.004)
    assert chomp.min_clearance(kin, scene.q_goal[None], grazed.obstacle_set()) == pytest.approx(0.004)
    config = ChompConfig(max_iterations=80, edge_samples=3, early_stop_clearance_m=0.05)
    seed = np.linspace(scene.q_start, scene.q_goal, 120)
    plain = chomp.optimize(seed, kin, grazed.obstacle_set(), config)
    assert plain.status == "iteration limit" and plain.iterations == 80
    ends = chomp.optimize(seed, kin, grazed.obstacle_set(),
                          config.model_copy(update={"early_stop_ends": True}))
    assert ends.status == "clear" and ends.iterations < 80
    assert chomp.min_clearance(kin, ends.trajectory, grazed.obstacle_set()) >= 0.002
    # ends that keep twice the threshold change nothing
    config = config.model_copy(update={"early_stop_clearance_m": 0.04})
    assert chomp.min_clearance(kin, np.stack([scene.q_start, scene.q_goal]), scene.obstacle_set()) > 0.08
    same = chomp.optimize(line.waypoints, kin, scene.obstacle_set(),
                          config.model_copy(update={"early_stop_ends": True}))
    reference = chomp.optimize(line.waypoints, kin, scene.obstacle_set(), config)
    assert np.array_equal(same.trajectory, reference.trajectory)
    assert (same.iterations, same.status) == (reference.iterations, reference.status)


def test_a_stalled_run_stops_and_stall_off_changes_nothing(known_scene, line, kin):
    scene, _ = known_scene
    stuck = ChompConfig(max_iterations=150, early_stop=False)  # never clear: it can only stall
    off = chomp.optimize(line.waypoints, kin, scene.obstacle_set(), stuck)
    assert off.status == "iteration limit" and off.iterations == 150
    stalled = chomp.optimize(line.waypoints, kin, scene.obstacle_set(),
                             stuck.model_copy(update={"stall_iterations": 10, "stall_improvement": 0.2}))
    assert stalled.status == "stalled" and 10 <= stalled.iterations < 150
    # the path is the plain run's after as many iterations
    short = chomp.optimize(line.waypoints, kin, scene.obstacle_set(),
                           stuck.model_copy(update={"max_iterations": stalled.iterations}))
    assert np.array_equal(short.trajectory, stalled.trajectory)
