"""CHOMP's compiled kernels against the numpy reference: the obstacle and self-collision terms
on random and adversarial points (on faces, mid-planes, axes, centres; NaN), and whole CHOMP
runs with ``kernel: numba`` against ``kernel: numpy``."""

from __future__ import annotations

import numpy as np
import pytest

from tests.manipulation.scene.test_broad_phase import _configurations, _scenes
from toolbox.manipulation.optimize import chomp, kernels
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.optimize.self_collision import (
    self_collision_pairs,
    self_forces,
)
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT
from toolbox.manipulation.scene.broad_phase import near_obstacles
from toolbox.manipulation.scene.obstacles import (
    Box,
    Cylinder,
    ObstacleSet,
    Sphere,
    pair_signed_distance,
    signed_distance_gradient,
)
from toolbox.manipulation.seeds.library import straight_line

RTOL, ATOL = 1e-10, 1e-13
_TILT = tuple(float(v) for v in np.array([0.9, 0.1, 0.3, 0.2]) / np.linalg.norm([0.9, 0.1, 0.3, 0.2]))


def _close(actual, expected):
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=ATOL, equal_nan=True)


@pytest.fixture(scope="module")
def pairs():
    return self_collision_pairs(DEFAULT_ROBOT)


def _adversarial_points(obstacles: ObstacleSet, rng) -> np.ndarray:
    """Points where the shapes' directions are undefined or tie: each centre, on its local
    axes and mid-planes, on its faces, edges and corners, just inside and outside them."""
    points = []
    for k, group in ((k, g) for g in (obstacles.yaw_boxes, obstacles.boxes, obstacles.cylinders,
                                       obstacles.spheres, obstacles.convexes) for k in range(len(g.columns))):
        c, rot = group.centers[k], group.rotations[k]
        if group is obstacles.yaw_boxes:
            rot = np.array([[rot[0, 0], -rot[1, 0], 0], [rot[1, 0], rot[0, 0], 0], [0, 0, 1.0]])
        half = np.resize(group.sizes[k], 3) if group.sizes.shape[1] else np.zeros(3)
        for local in ([0, 0, 0], [half[0], 0, 0], [0, half[1], 0], [0, 0, half[2]],
                      [half[0], half[1], 0], half, -half, [half[0], -half[1], half[2]],
                      [0.5 * half[0], 0, 0], [0, 0, 0.5 * half[2]], [half[0], half[0], 0]):
            for scale in (1.0, 1.0 - 1e-9, 1.0 + 1e-9, 1.5):
                points.append(c + rot @ (scale * np.asarray(local, dtype=float)))
    points = np.array(points)
    return np.vstack([points, points + rng.normal(scale=0.05, size=points.shape)])


def _tied_scene() -> ObstacleSet:
    """A cube (ties between all three faces), a tilted box, a cylinder and a sphere."""
    return ObstacleSet.from_obstacles([
        Box("cube", (0.5, 0.0, 0.3), (0.2, 0.2, 0.2)),
        Box("tilted", (0.2, 0.4, 0.5), (0.1, 0.3, 0.2), quaternion_wxyz=_TILT),
        Cylinder("post", (-0.3, 0.2, 0.4), 0.05, 0.6),
        Sphere("ball", (0.0, -0.4, 0.6), 0.1),
    ])


@pytest.mark.parametrize("scene", ["yaw boxes", "mixed shapes", "tied"])
def test_each_point_obstacle_distance_and_gradient_is_the_references(scene):
    rng = np.random.default_rng(3)
    obstacles = _tied_scene() if scene == "tied" else _scenes(rng)[scene]
    points = np.vstack([_adversarial_points(obstacles, rng),
                        rng.uniform(-0.8, 1.0, size=(300, 3))])
    eps = 10.0  # every pair pays: each gradient is seen
    for k in range(len(obstacles)):
        one = ObstacleSet.from_obstacles([obstacles.obstacles[k]])
        index = np.zeros(len(points), dtype=int)
        d = pair_signed_distance(points, one, index)
        grad = signed_distance_gradient(points, one, index)
        cost, dc = chomp._hinge(d, eps)
        at, *broad = kernels.single_cluster(points)
        for cap in (np.inf, 20.0):
            v, c, smallest = kernels.obstacle_term(at, np.zeros(1), *broad,
                                                   *kernels.packed_obstacles(one), eps, cap)
            _close(smallest, np.minimum(d, cap))
            _close(c, cost)
            _close(v[:, 0], grad * dc[:, None])


@pytest.mark.parametrize("scene", ["yaw boxes", "mixed shapes"])
def test_the_obstacle_term_on_the_arm_is_the_references(kin, scene):
    obstacles = _scenes(np.random.default_rng(8))[scene]
    q = _configurations(kin, 150, 9)
    q[7, 2] = np.nan  # a configuration that is not a number
    poses = kin.link_poses(q)
    centers = kin.sphere_centers(None, poses)
    b, s, k, d, exact = near_obstacles(kin, poses, centers, obstacles, 0.06)
    active = d < 0.06
    cost, dc = chomp._hinge(d[active], 0.06)
    g = signed_distance_gradient(centers[b[active], s[active]], obstacles, k[active]) * dc[:, None]
    v_ref = np.zeros_like(centers)
    np.add.at(v_ref, (b[active], s[active]), g)
    v, c, smallest = kernels.obstacle_forces(kin, poses, centers, obstacles, 0.06)
    assert np.isnan(smallest[7]) and np.isnan(exact[7])
    assert c[7] == 0.0 and not v[7].any()  # its bounds are NaN: nothing is measured there
    _close(smallest, exact)
    _close(c, np.bincount(b[active], cost, minlength=len(q)))
    _close(v, v_ref)
    assert (c > 0).sum() > 10
    v, c, capped = kernels.obstacle_forces(kin, poses, centers, obstacles, 0.06, 0.015)
    b, s, k, d, reference = near_obstacles(kin, poses, centers, obstacles, 0.06, False)
    _close(capped, reference)
    active = d < 0.06
    cost, dc = chomp._hinge(d[active], 0.06)
    g = signed_distance_gradient(centers[b[active], s[active]], obstacles, k[active]) * dc[:, None]
    v_ref = np.zeros_like(centers)
    np.add.at(v_ref, (b[active], s[active]), g)
    _close(c, np.bincount(b[active], cost, minlength=len(q)))
    _close(v, v_ref)
    assert c[7] > 0.0  # capped, the NaN configuration's finite spheres pay


def test_the_self_collision_term_is_the_references(kin, pairs):
    q = _configurations(kin, 200, 10)
    q[3] = np.nan
    poses = kin.link_poses(q)
    centers = kin.sphere_centers(None, poses)
    for cap in (None, 0.015):
        v_ref, c_ref, apart_ref = self_forces(kin, pairs, poses, centers, chomp._hinge, 0.02, cap)
        v, c, apart = kernels.pair_forces(kin, poses, centers, pairs, 0.02, cap)
        assert np.isnan(apart[3]) and np.isnan(apart_ref[3])
        _close(apart, apart_ref)
        _close(c, c_ref)
        _close(v, v_ref)
        assert (c_ref > 0).sum() > 5


def test_chomps_gradient_with_the_kernels_is_the_numpy_one(kin, pairs):
    obstacles = _scenes(np.random.default_rng(8))["mixed shapes"]
    q = _configurations(kin, 80, 11)
    term = chomp.SelfTerm(pairs, 1.0, 0.02)
    for self_term in (None, term):
        for cap in (None, 0.015):
            reference = chomp.obstacle_gradient(kin, q, obstacles, 0.06, self_term, cap)
            compiled = chomp.compiled_obstacle_gradient(kin, q, obstacles, 0.06, self_term, cap)
            for a, b in zip(compiled, reference):
                _close(a, b)
        assert chomp.min_clearance(kin, q, obstacles, self_term, "numba") == pytest.approx(
            chomp.min_clearance(kin, q, obstacles, self_term), rel=RTOL, abs=ATOL)


def test_no_obstacles_and_no_pairs_give_the_references_empty_answers(kin):
    poses = kin.link_poses(_configurations(kin, 3, 1))
    centers = kin.sphere_centers(None, poses)
    nothing = ObstacleSet.from_obstacles([])
    v, c, smallest = kernels.obstacle_forces(kin, poses, centers, nothing, 0.06)
    assert not v.any() and not c.any() and np.isinf(smallest).all()
    assert (kernels.obstacle_forces(kin, poses, centers, nothing, 0.06, 0.015)[2] == 0.06).all()
    none = self_collision_pairs(DEFAULT_ROBOT)
    empty = type(none)(none.first[:0], none.second[:0], none.radius_sum[:0], none.base_center_W)
    v, c, apart = kernels.pair_forces(kin, poses, centers, empty, 0.02)
    assert not v.any() and not c.any() and np.isinf(apart).all()


@pytest.mark.parametrize("update", [{}, {"edge_samples": 2, "self_collision_weight": 1.0,
                                         "early_stop_ends": True, "stall_iterations": 10}])
def test_a_chomp_run_with_numba_ends_as_the_numpy_one(known_scene, small_config, kin, update):
    scene, _ = known_scene
    seed = straight_line(scene.q_start, scene.q_goal, small_config.seeds.n_waypoints)
    config = small_config.optimizer.model_copy(update={**update, "kernel": "numpy"})  # the reference
    pairs = self_collision_pairs(DEFAULT_ROBOT) if update else None
    reference = chomp.optimize(seed.waypoints, kin, scene.obstacle_set(), config,
                               self_pairs=pairs)
    compiled = chomp.optimize(seed.waypoints, kin, scene.obstacle_set(),
                              config.model_copy(update={"kernel": "numba"}), self_pairs=pairs)
    assert (compiled.status, compiled.iterations) == (reference.status, reference.iterations)
    assert reference.iterations > 1
    np.testing.assert_allclose(compiled.trajectory, reference.trajectory, rtol=0, atol=1e-9)
    assert compiled.min_clearance_m == pytest.approx(reference.min_clearance_m, abs=1e-9)


def test_the_kernel_is_a_chomp_setting(kin):
    assert ChompConfig().kernel == "numba"
    assert ChompConfig(kernel="numpy").kernel == "numpy"
    kernels.warm_up()  # the benchmark's warm-up runs


def test_the_kernels_are_compiled_before_a_numba_run_is_timed(known_scene, small_config, kin, monkeypatch):
    scene, _ = known_scene
    seed = straight_line(scene.q_start, scene.q_goal, small_config.seeds.n_waypoints)
    config = small_config.optimizer.model_copy(update={"kernel": "numba"})
    monkeypatch.setattr(chomp, "_WARMED", set())
    calls = []
    real = chomp.optimize
    monkeypatch.setattr(chomp, "optimize", lambda *a, **k: calls.append(a[3]) or real(*a, **k))
    first = real(seed.waypoints, kin, scene.obstacle_set(), config)
    again = real(seed.waypoints, kin, scene.obstacle_set(), config)
    dry = [c for c in calls if c.max_iterations == 2 and c.time_limit_s == float("inf")]
    assert len(dry) == 1 and len(chomp._WARMED) == 1  # once per process and code path
    np.testing.assert_array_equal(first.trajectory, again.trajectory)
    assert first.status == again.status and "time limit" not in first.status
