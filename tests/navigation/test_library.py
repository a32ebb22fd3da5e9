"""The path library and the vectorized costing of paths from a pose (incl. lethal cells)."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.navigation.config import LibraryConfig
from toolbox.navigation.library import PathCoster, build_library
from toolbox.navigation.map_files import TerrainMap

CELL = 0.5


def flat_map(cost: np.ndarray) -> TerrainMap:
    return TerrainMap(overhead_rgb=np.zeros(cost.shape + (3,), np.uint8), cost_per_m=cost,
                      class_map=None, class_names=(), cell_size_m=CELL)


@pytest.fixture(scope="module")
def library():
    return build_library(LibraryConfig(length_m=5.0, n_curvature_levels=23,
                                       max_curvature_per_m=0.4), CELL)


def test_mother_set_shape_and_geometry(library):
    assert library.n_paths == 529 >= 500
    assert library.n_steps == 10
    np.testing.assert_array_equal(library.points_m[:, 0], 0.0)
    segment = np.linalg.norm(np.diff(library.points_m, axis=1), axis=-1)
    # chords of arcs turning at most 0.2 rad per 0.5 m stay within 0.5% of the arc length
    assert np.all(segment <= CELL + 1e-9) and np.all(segment >= CELL * 0.995)
    assert len(set(library.ids())) == library.n_paths
    # a constant-curvature arc ends on its circle: (sin(kL)/k, (1 - cos(kL))/k)
    k0, k1 = library.curvatures_per_m.T
    i = int(np.flatnonzero((k0 == k1) & (k0 > 0.1))[0])
    k, length = k0[i], 5.0
    np.testing.assert_allclose(library.points_m[i, -1], [np.sin(k * length) / k,
                                                         (1 - np.cos(k * length)) / k], atol=1e-4)
    np.testing.assert_allclose(library.headings_rad[i, -1], k * length, atol=1e-9)


def test_cost_on_uniform_map_is_cost_times_length_plus_cost_to_go(library):
    coster = PathCoster(library, flat_map(np.full((60, 60), 3.0)))
    cost_to_go = np.arange(60 * 60, dtype=float).reshape(60, 60)
    goal = coster.goal_field(np.array([1.0, 1.0]), 0.5, cost_to_go)
    pose = np.array([15.2, 15.1, 0.3])
    costs = coster.cost(pose, goal)
    assert not costs.lethal.any()
    np.testing.assert_allclose(costs.integral, 3.0 * 5.0)
    end = costs.points_m[:, -1]
    rows, cols = (np.floor(end[:, 1] / CELL).astype(int), np.floor(end[:, 0] / CELL).astype(int))
    np.testing.assert_allclose(costs.cost, 15.0 + cost_to_go[rows, cols])


def test_vectorized_cost_matches_a_loop(library):
    rng = np.random.default_rng(0)
    cost = rng.uniform(1.0, 5.0, (50, 50))
    cost[rng.random(cost.shape) < 0.03] = np.inf
    coster = PathCoster(library, flat_map(cost))
    goal = coster.goal_field(np.array([2.0, 2.0]), 1.0, rng.uniform(0, 100, (50, 50)))
    pose = np.array([12.3, 11.8, -2.0])
    indices = rng.choice(library.n_paths, 30, replace=False)
    costs = coster.cost(pose, goal, indices)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    for n, i in enumerate(indices):
        total = 0.0
        for x, y in library.points_m[i, 1:]:
            wx, wy = pose[0] + c * x - s * y, pose[1] + s * x + c * y
            total += cost[int(wy // CELL), int(wx // CELL)] * CELL
        if np.isfinite(total):
            total += goal.cost_to_go[int(wy // CELL), int(wx // CELL)]
        assert costs.cost[n] == pytest.approx(total) if np.isfinite(total) else costs.lethal[n]


def test_lethal_cells_and_leaving_the_map_make_a_path_lethal(library):
    cost = np.ones((40, 40))
    cost[:, 26] = np.inf  # a wall 3 m ahead of the rover (x = 13.0 .. 13.5 m)
    coster = PathCoster(library, flat_map(cost))
    goal = coster.goal_field(np.array([30.0, 30.0]), 0.5, np.zeros((40, 40)))
    straight = int(np.argmin(np.abs(library.curvatures_per_m).sum(axis=1)))
    ahead = coster.cost(np.array([10.0, 10.0, 0.0]), goal, [straight])
    assert ahead.lethal[0] and np.isinf(ahead.cost[0])
    behind = coster.cost(np.array([10.0, 10.0, np.pi]), goal, [straight])
    assert not behind.lethal[0] and behind.cost[0] == pytest.approx(5.0)
    off_map = coster.cost(np.array([2.0, 10.0, np.pi]), goal, [straight])
    assert off_map.lethal[0]


def test_path_crossing_the_goal_is_charged_only_up_to_the_crossing(library):
    cost = np.full((40, 40), 2.0)
    cost[:, 30:] = np.inf  # lethal beyond the goal: never reached, never charged
    coster = PathCoster(library, flat_map(cost))
    goal = coster.goal_field(np.array([12.0, 10.0]), 0.6, np.full((40, 40), 50.0))
    straight = int(np.argmin(np.abs(library.curvatures_per_m).sum(axis=1)))
    costs = coster.cost(np.array([10.0, 10.0, 0.0]), goal, [straight])
    hit = int(costs.goal_sample[0])
    assert hit == 3  # first sample within 0.6 m of x = 12: x = 11.5
    assert not costs.lethal[0]
    assert costs.cost[0] == pytest.approx(2.0 * CELL * hit)  # no cost-to-go added


def test_heading_term_charges_ending_away_from_the_descent_direction(library):
    from toolbox.navigation.library import descent_headings

    cost = np.full((40, 40), 2.0)
    cost_to_go = np.tile(np.arange(40, dtype=float), (40, 1))  # falls towards -x (west)
    heading = descent_headings(cost_to_go)
    np.testing.assert_allclose(np.abs(heading[5:35, 5:35]), np.pi, atol=1e-9)
    coster = PathCoster(library, flat_map(cost))
    plain = coster.goal_field(np.array([1.0, 1.0]), 0.5, cost_to_go)
    turned = coster.goal_field(np.array([1.0, 1.0]), 0.5, cost_to_go, heading_penalty_m=8.0)
    straight = [int(np.argmin(np.abs(library.curvatures_per_m).sum(axis=1)))]
    west, east = np.array([10.0, 10.0, np.pi]), np.array([10.0, 10.0, 0.0])
    assert coster.cost(west, turned, straight).cost[0] == pytest.approx(
        coster.cost(west, plain, straight).cost[0])
    assert coster.cost(east, turned, straight).cost[0] == pytest.approx(
        coster.cost(east, plain, straight).cost[0] + 8.0 * 2.0)
