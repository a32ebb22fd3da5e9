"""CHOMP's self-collision term: which sphere pairs it keeps apart, its gradient, its effect."""

import numpy as np
import pytest

from toolbox.manipulation.optimize import chomp
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.scene.obstacles import ObstacleSet
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT, build_scene_model
from toolbox.manipulation.optimize.self_collision import (
    SAMPLES,
    pair_distances,
    self_clearance,
    self_collision_pairs,
)

NO_OBSTACLES = ObstacleSet.from_obstacles([])


@pytest.fixture(scope="module")
def pairs():
    return self_collision_pairs(DEFAULT_ROBOT)


@pytest.fixture(scope="module")
def robot_alone():
    return build_scene_model(None, 0.01, DEFAULT_ROBOT)


def _folded(kin, pairs, below: float, count: int = 1):
    """``count`` configurations within the limits where some kept pair is closer than ``below``."""
    rng = np.random.default_rng(3)
    q = rng.uniform(kin.q_lower, kin.q_upper, size=(3000, kin.n_joints))
    close = q[self_clearance(kin, pairs, q) < below]
    assert len(close) >= count
    return close[:count]


def test_pairs_ride_on_different_links_on_bodies_the_checker_does_not_filter(kin, pairs,
                                                                            robot_alone):
    assert len(pairs) > 0 and np.all(pairs.first < len(kin.sphere_radius))
    links = np.concatenate([kin.sphere_link, np.zeros(len(kin.base_sphere_radius), dtype=int)])
    assert np.all(links[pairs.first] != links[pairs.second])
    names = kin.sphere_body + kin.base_sphere_body
    plant, filtered = robot_alone.plant, robot_alone.checker.GetFilteredCollisionMatrix()

    def index(i):
        return int(plant.GetBodyByName(names[i], robot_alone.arm).index())

    assert all(filtered[index(a), index(b)] == 0 for a, b in zip(pairs.first, pairs.second))
    assert np.any(pairs.second >= len(kin.sphere_radius))  # the base's spheres take part
    radii = np.concatenate([kin.sphere_radius, kin.base_sphere_radius])
    np.testing.assert_allclose(pairs.radius_sum, radii[pairs.first] + radii[pairs.second])


def test_kept_pairs_are_apart_wherever_the_checker_finds_no_self_collision(kin, pairs,
                                                                          robot_alone):
    """Fresh samples (not the ones the pairs were chosen on): where the real geometry is
    free, no kept pair overlaps, so the term never pushes the arm out of a valid posture; and
    it sees a share of the real self-collisions."""
    rng = np.random.default_rng(99)
    q = rng.uniform(kin.q_lower, kin.q_upper, size=(5 * SAMPLES, kin.n_joints))
    free = np.array(robot_alone.checker.CheckConfigsCollisionFree(q), dtype=bool)
    apart = self_clearance(kin, pairs, q)
    assert (~free).sum() > 20  # the iiwa's limits leave few self-collisions
    assert np.mean(apart[free] < 0) < 0.002
    assert np.mean(apart[~free] < 0) > 0.5


def test_self_term_gradient_matches_finite_differences(kin, pairs):
    term = chomp.SelfTerm(pairs, weight=1.0, epsilon_m=0.02)
    for q in _folded(kin, pairs, 0.01, count=3):
        q = q[None]
        grad, cost, clear = chomp.obstacle_gradient(kin, q, NO_OBSTACLES, 0.06, term)
        assert cost[0] > 0 and clear[0] < 0.01 and np.any(grad)
        for j in range(kin.n_joints):
            dq = np.zeros_like(q)
            dq[0, j] = 1e-6
            numeric = (chomp.obstacle_gradient(kin, q + dq, NO_OBSTACLES, 0.06, term)[1]
                       - chomp.obstacle_gradient(kin, q - dq, NO_OBSTACLES, 0.06, term)[1]) / 2e-6
            assert grad[0, j] == pytest.approx(numeric[0], abs=1e-6)


def test_the_term_adds_its_cost_and_weight_zero_ignores_the_pairs(kin, pairs, known_scene):
    """Where pairs overlap the term adds cost and a push; at weight 0 the pairs are not used:
    the same floats as without them."""
    scene, _ = known_scene
    q = _folded(kin, pairs, 0.0, count=4)
    plain = chomp.obstacle_gradient(kin, q, scene.obstacle_set(), 0.06)
    with_term = chomp.obstacle_gradient(kin, q, scene.obstacle_set(), 0.06,
                                        chomp.SelfTerm(pairs, 1.0, 0.02))
    assert np.all(with_term[1] > plain[1]) and not np.array_equal(plain[0], with_term[0])
    np.testing.assert_array_equal(with_term[2], np.minimum(plain[2],
                                                           self_clearance(kin, pairs, q)))
    seed = np.linspace(scene.q_start, scene.q_goal, 12)
    a = chomp.optimize(seed, kin, scene.obstacle_set(), ChompConfig(max_iterations=10))
    b = chomp.optimize(seed, kin, scene.obstacle_set(), ChompConfig(max_iterations=10),
                       self_pairs=pairs)
    assert np.array_equal(a.trajectory, b.trajectory)
    with pytest.raises(ValueError, match="self_pairs"):
        chomp.optimize(seed, kin, scene.obstacle_set(), ChompConfig(self_collision_weight=1.0))


def test_the_term_pushes_overlapping_spheres_apart(kin, pairs):
    """A path through a folded posture: CHOMP with the term ends with every kept pair apart."""
    folded = _folded(kin, pairs, -0.02)[0]
    d, _ = pair_distances(pairs, kin.sphere_centers(folded[None]))
    assert d.min() < -0.02
    start = np.clip(folded - 0.4, kin.q_lower + 0.05, kin.q_upper - 0.05)
    goal = np.clip(folded + 0.4, kin.q_lower + 0.05, kin.q_upper - 0.05)
    seed = np.vstack([np.linspace(start, folded, 8), np.linspace(folded, goal, 8)[1:]])
    assert self_clearance(kin, pairs, seed).min() < 0
    blind = chomp.optimize(seed, kin, NO_OBSTACLES, ChompConfig(max_iterations=80))
    assert self_clearance(kin, pairs, blind.trajectory[1:-1]).min() < 0.0
    config = ChompConfig(max_iterations=80, self_collision_weight=1.0)
    result = chomp.optimize(seed, kin, NO_OBSTACLES, config, self_pairs=pairs)
    assert self_clearance(kin, pairs, result.trajectory[1:-1]).min() >= 0.0


def test_a_domain_with_the_term_evaluates_and_keys_apart():
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.domain import ManipulationDomain

    base = ('{"seeds": {"n_left": 1, "n_right": 1, "n_waypoints": 16}, "optimizer": {"kind": '
            '"chomp", "max_iterations": 20%s}, "obstacles": {"families": [{"kind": "clutter"}]}}')
    plain = ManipulationDomain(ManipulationConfig.model_validate_json(base % ""), random_seed=3)
    term = ManipulationDomain(ManipulationConfig.model_validate_json(
        base % ', "self_collision_weight": 1.0'), random_seed=3)
    assert plain.evaluation_key() != term.evaluation_key()
    assert plain.evaluation_key() == ManipulationDomain(ManipulationConfig.model_validate_json(
        base % ', "self_collision_weight": 0.0, "self_collision_epsilon_m": 0.02'),
        random_seed=3).evaluation_key()
    scene = term.environment("train", 0, np.random.SeedSequence(4))
    evaluations = term.evaluate(scene, term.action_ids())
    assert len(evaluations) == 2 and all(e.status for e in evaluations)
    assert any(e.success for e in evaluations)

