"""The spheres' broad phase: its bounds hold, it finds every pair that matters, and what CHOMP,
the features and the clearance checks get from it is the dense computation's answer, bit for
bit (the dense computation is written out here as the reference)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.manipulation.scene.test_obstacles import _mixed_scene, _random_quaternion, _yaw_scene
from toolbox.manipulation.optimize import chomp
from toolbox.manipulation.scene.broad_phase import (
    arm_clusters,
    link_bounds,
    make_clusters,
    near_obstacles,
    near_pairs,
)
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.scene.obstacles import (
    Box,
    Convex,
    ObstacleSet,
    signed_distance,
    signed_distance_gradient,
)
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT
from toolbox.manipulation.optimize.self_collision import (
    pair_distances,
    self_clearance,
    self_collision_pairs,
    self_forces,
)

CORNERS = [(x, y, z) for x in (-0.2, 0.2) for y in (-0.1, 0.1) for z in (-0.05, 0.05)]


def _scenes(rng):
    """A yaw-box scene (its own code path) and a mixed one with every shape, near the arm."""
    yaw = ObstacleSet.from_obstacles([Box(*s) for s in _yaw_scene(rng, 12)])
    mixed = ObstacleSet.from_obstacles(
        _mixed_scene(rng) + [Convex("crate", (0.4, 0.1, 0.5), CORNERS, "crate.obj",
                                    quaternion_wxyz=_random_quaternion(rng))])
    return {"yaw boxes": yaw, "mixed shapes": mixed}


@pytest.fixture(scope="module")
def pairs():
    return self_collision_pairs(DEFAULT_ROBOT)


def _configurations(kin, n, seed):
    return np.random.default_rng(seed).uniform(kin.q_lower, kin.q_upper, size=(n, kin.n_joints))


def test_every_sphere_lies_inside_its_clusters_bounding_sphere(kin):
    clusters = arm_clusters(kin)
    assert len(clusters.link) < len(kin.sphere_link)  # clusters do group spheres
    assert sorted(clusters.members) == list(range(len(kin.sphere_link)))
    poses = kin.link_poses(_configurations(kin, 200, 1))
    centers = kin.sphere_centers(None, poses)
    world = clusters.world_centers(poses)[:, clusters.cluster_of]  # (B, S, 3)
    reach = np.linalg.norm(centers - world, axis=2) + kin.sphere_radius
    assert np.all(reach <= clusters.radius[clusters.cluster_of])
    assert np.all(reach - 2 * kin.sphere_radius >= clusters.slack[clusters.cluster_of] - 2e-9)
    assert np.all(clusters.link[clusters.cluster_of] == kin.sphere_link)


def test_every_cluster_lies_inside_its_links_bounding_sphere(kin):
    clusters, bounds = arm_clusters(kin), link_bounds(kin)
    sizes = np.diff(bounds.start)
    assert len(bounds.link) == len(set(clusters.link)) and sizes.max() > 1  # one has several
    assert sorted(bounds.members) == list(range(len(clusters.link)))
    poses = kin.link_poses(_configurations(kin, 200, 3))
    world = clusters.world_centers(poses)
    around = bounds.world_centers(poses)[:, bounds.cluster_of]  # (B, G, 3)
    reach = np.linalg.norm(world - around, axis=2) + clusters.radius
    assert np.all(reach <= bounds.radius[bounds.cluster_of])
    for l in np.nonzero(sizes == 1)[0]:  # a link of one cluster has its cluster's own sphere
        g = bounds.members[bounds.start[l]]
        assert np.array_equal(bounds.center_L[l], clusters.center_L[g])
        assert bounds.radius[l] == clusters.radius[g]


def test_clusters_hold_at_most_the_cluster_size_and_never_mix_links():
    rng = np.random.default_rng(2)
    link = rng.integers(1, 4, 40)
    clusters = make_clusters(link, rng.normal(size=(40, 3)), rng.uniform(0.01, 0.1, 40), size=3)
    sizes = np.diff(clusters.start)
    assert sizes.max() <= 3 and sizes.sum() == 40
    for g in range(len(sizes)):
        assert set(link[clusters.members[clusters.start[g]:clusters.start[g + 1]]]) == {clusters.link[g]}


@pytest.mark.parametrize("scene", ["yaw boxes", "mixed shapes"])
def test_near_obstacles_gives_the_dense_answer_bit_for_bit(kin, scene):
    obstacles = _scenes(np.random.default_rng(5))[scene]
    poses = kin.link_poses(_configurations(kin, 150, 6))
    centers = kin.sphere_centers(None, poses)
    dense = signed_distance(centers, obstacles)[0] - kin.sphere_radius[None, :, None]
    smallest = dense.min(axis=(1, 2))
    for within in (0.0, 0.06, 0.2):
        b, s, k, d, minimum = near_obstacles(kin, poses, centers, obstacles, within)
        assert np.array_equal(d, dense[b, s, k]) and np.array_equal(minimum, smallest)
        key = (b * centers.shape[1] + s) * len(obstacles) + k
        assert np.all(np.diff(key) > 0)  # the dense order, each pair once
        close = dense < within
        assert close.any() and close.sum() == (d < within).sum()  # every close pair is found
        assert np.array_equal(np.argwhere(close), np.stack([b, s, k], 1)[d < within])
        b, s, k, d_capped, capped = near_obstacles(kin, poses, centers, obstacles, within, False)
        assert np.array_equal(capped, np.minimum(smallest, within))
        assert np.array_equal(d_capped, dense[b, s, k])
        assert np.array_equal(np.argwhere(close), np.stack([b, s, k], 1)[d_capped < within])
        if within == 0.0:  # the bounds do rule most pairs out
            assert len(d_capped) < dense.size / 3
    assert np.array_equal(clearance(kin, None, obstacles, poses, centers), smallest)


def test_near_pairs_gives_the_dense_answer_bit_for_bit(kin, pairs):
    poses = kin.link_poses(_configurations(kin, 300, 7))
    centers = kin.sphere_centers(None, poses)
    dense, _ = pair_distances(pairs, centers)
    for within in (0.0, 0.02, 0.1):
        b, p, diff, length, d, minimum = near_pairs(kin, pairs, poses, centers, within)
        assert np.array_equal(d, dense[b, p]) and np.array_equal(minimum, dense.min(axis=1))
        assert np.all(np.diff(b * len(pairs) + p) > 0)
        assert np.array_equal(np.argwhere(dense < within), np.stack([b, p], 1)[d < within])
        np.testing.assert_allclose(np.linalg.norm(diff, axis=1), length, rtol=1e-12)
        b, p, _, _, d, capped = near_pairs(kin, pairs, poses, centers, within, False)
        assert np.array_equal(capped, np.minimum(dense.min(axis=1), within))
        assert np.array_equal(np.argwhere(dense < within), np.stack([b, p], 1)[d < within])
    assert (dense < 0.02).any()


def _dense_obstacle_gradient(kin, q, boxes, eps, self_term=None):
    """CHOMP's obstacle gradient measuring every sphere pair (the reference)."""
    poses = kin.link_poses(q)
    centers = kin.sphere_centers(q, poses)
    n_b, n_s = centers.shape[:2]
    d = signed_distance(centers, boxes)[0] - kin.sphere_radius[None, :, None]
    active = d < eps
    cost, dc = chomp._hinge(d[active], eps)
    b_idx, s_idx, k_idx = np.nonzero(active)
    g = signed_distance_gradient(centers[b_idx, s_idx], boxes, k_idx) * dc[:, None]
    flat = b_idx * n_s + s_idx
    v = np.stack([np.bincount(flat, g[:, i], minlength=n_b * n_s) for i in range(3)], axis=1)
    v = v.reshape(n_b, n_s, 3)
    costs = np.bincount(b_idx, cost, minlength=n_b)
    clearances = d.min(axis=(1, 2)) if d.size else np.full(n_b, np.inf)
    if self_term is not None:
        pd, unit = pair_distances(self_term.pairs, centers)
        b2, p2 = np.nonzero(pd < self_term.epsilon_m)
        c2, dc2 = chomp._hinge(pd[b2, p2], self_term.epsilon_m)
        push = unit[b2, p2] * dc2[:, None]
        first, second = self_term.pairs.first[p2], self_term.pairs.second[p2]
        moving = second < n_s
        flat2 = np.concatenate([b2 * n_s + first, b2[moving] * n_s + second[moving]])
        forces = np.concatenate([push, -push[moving]])
        v_self = np.stack([np.bincount(flat2, forces[:, i], minlength=n_b * n_s)
                           for i in range(3)], axis=1).reshape(n_b, n_s, 3)
        v = v + self_term.weight * v_self
        costs = costs + self_term.weight * np.bincount(b2, c2, minlength=n_b)
        clearances = np.minimum(clearances, pd.min(axis=1))
    pxv = chomp._cross(centers, v)
    onehot = chomp._link_onehot(kin)
    by_link_pxv, by_link_v = onehot @ pxv, onehot @ v
    suffix_pxv = np.cumsum(by_link_pxv[:, ::-1], axis=1)[:, ::-1][:, 1:]
    suffix_v = np.cumsum(by_link_v[:, ::-1], axis=1)[:, ::-1][:, 1:]
    return kin.joint_space_gradient(poses, suffix_pxv, suffix_v), costs, clearances


@pytest.mark.parametrize("scene", ["yaw boxes", "mixed shapes"])
def test_chomps_gradient_cost_and_clearance_are_the_dense_ones(kin, pairs, scene):
    boxes = _scenes(np.random.default_rng(8))[scene]
    q = _configurations(kin, 120, 9)
    term = chomp.SelfTerm(pairs, 1.0, 0.02)
    for self_term in (None, term):
        g_ref, c_ref, clear_ref = _dense_obstacle_gradient(kin, q, boxes, 0.06, self_term)
        g, c, clear = chomp.obstacle_gradient(kin, q, boxes, 0.06, self_term)
        assert np.array_equal(g, g_ref) and np.array_equal(c, c_ref)
        assert np.array_equal(clear, clear_ref)
        g, c, capped = chomp.obstacle_gradient(kin, q, boxes, 0.06, self_term, cap_m=0.015)
        assert np.array_equal(g, g_ref) and np.array_equal(c, c_ref)
        cap = 0.06 if self_term is None else np.minimum(
            _dense_obstacle_gradient(kin, q, boxes, 0.06)[2].clip(max=0.06),
            pair_distances(pairs, kin.sphere_centers(q))[0].min(axis=1).clip(max=0.02))
        assert np.array_equal(capped, np.minimum(clear_ref, 0.06) if self_term is None else cap)
        assert (c_ref > 0).any()


def test_self_forces_and_clearance_are_the_dense_ones(kin, pairs):
    q = _configurations(kin, 200, 10)
    poses = kin.link_poses(q)
    centers = kin.sphere_centers(None, poses)
    dense, _ = pair_distances(pairs, centers)
    assert np.array_equal(self_clearance(kin, pairs, q), dense.min(axis=1))
    v, cost, apart = self_forces(kin, pairs, poses, centers, chomp._hinge, 0.02)
    _, c_ref, _ = _dense_obstacle_gradient(kin, q, ObstacleSet.from_obstacles([]), 0.06,
                                           chomp.SelfTerm(pairs, 1.0, 0.02))
    assert np.array_equal(cost, c_ref) and np.array_equal(apart, dense.min(axis=1))
    assert (cost > 0).any() and v.shape == centers.shape


def test_a_chomp_run_is_the_same_with_early_stop_checks_capped(kin, known_scene):
    """The early stop compares capped clearances: the run (iterations, status, path) is the
    one the exact clearances give, here with the reference gradient swapped in."""
    scene, _ = known_scene
    config = ChompConfig(max_iterations=40, edge_samples=2)
    seed = np.linspace(scene.q_start, scene.q_goal, 20)
    ours = chomp.optimize(seed, kin, scene.obstacle_set(), config)
    original = chomp.obstacle_gradient
    try:
        chomp.obstacle_gradient = lambda kin, q, boxes, eps, self_term=None, cap_m=None: (
            _dense_obstacle_gradient(kin, q, boxes, eps, self_term))
        reference = chomp.optimize(seed, kin, scene.obstacle_set(), config)
    finally:
        chomp.obstacle_gradient = original
    assert np.array_equal(ours.trajectory, reference.trajectory)
    assert (ours.iterations, ours.status) == (reference.iterations, reference.status)
    assert ours.status == "clear"  # the early stop did fire


def test_a_configuration_that_is_not_a_number_has_no_clearance(kin, pairs):
    """As the dense minimum: NaN there, the other configurations' values untouched."""
    obstacles = _scenes(np.random.default_rng(11))["mixed shapes"]
    q = _configurations(kin, 5, 12)
    for row in (1, 4):
        bad = q.copy()
        bad[row, 3] = np.nan
        for minimum in (clearance(kin, bad, obstacles), self_clearance(kin, pairs, bad)):
            assert np.isnan(minimum[row]) and not np.isnan(np.delete(minimum, row)).any()
        assert np.array_equal(np.delete(clearance(kin, bad, obstacles), row),
                              np.delete(clearance(kin, q, obstacles), row))
        poses = kin.link_poses(bad)
        capped = near_obstacles(kin, poses, kin.sphere_centers(None, poses), obstacles, 0.06, False)[4]
        assert np.isnan(capped[row])  # never read as clear


def test_the_pair_table_follows_the_arm_it_is_used_with(kin, pairs):
    """A table built for one arm's spheres is not reused for another's."""
    from dataclasses import replace

    fat = replace(kin, sphere_center_L=1.5 * kin.sphere_center_L,  # spheres elsewhere
                  sphere_radius=kin.sphere_radius + 0.02)
    q = _configurations(kin, 50, 13)
    poses = kin.link_poses(q)
    near_pairs(kin, pairs, poses, kin.sphere_centers(None, poses), 0.0)  # the table, for kin
    assert "_broad_phase_table" in pairs.__dict__
    for arm in (kin, fat, kin):
        poses = arm.link_poses(q)
        centers = arm.sphere_centers(None, poses)
        radii = np.concatenate([arm.sphere_radius, arm.base_sphere_radius])
        wider = replace(pairs, radius_sum=radii[pairs.first] + radii[pairs.second])
        wider.__dict__.update({k: v for k, v in pairs.__dict__.items() if k.startswith("_broad")})
        dense, _ = pair_distances(wider, centers)
        assert np.array_equal(near_pairs(arm, wider, poses, centers, -np.inf)[5], dense.min(axis=1))
