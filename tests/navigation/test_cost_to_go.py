"""Cost-to-go (8-connected Dijkstra) against a brute-force Bellman–Ford on small grids."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from toolbox.navigation.cost_to_go import CostToGoGraph, cost_to_go


def brute_force(cost: np.ndarray, cell: float, goal: tuple[int, int]) -> np.ndarray:
    h, w = cost.shape
    value = np.full((h, w), np.inf)
    value[goal] = 0.0
    for _ in range(h * w):
        changed = False
        for r, c in itertools.product(range(h), range(w)):
            if not np.isfinite(cost[r, c]):
                continue
            for dr, dc in itertools.product((-1, 0, 1), repeat=2):
                rr, cc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= rr < h and 0 <= cc < w):
                    continue
                if not np.isfinite(cost[rr, cc]):
                    continue
                candidate = value[rr, cc] + cell * np.hypot(dr, dc) * (cost[r, c] + cost[rr, cc]) / 2
                if candidate < value[r, c] - 1e-12:
                    value[r, c] = candidate
                    changed = True
        if not changed:
            break
    return value


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 9.0, (7, 6))
    cost[rng.random(cost.shape) < 0.2] = np.inf
    goal = tuple(int(v) for v in np.argwhere(np.isfinite(cost))[0])
    expected = brute_force(cost, 0.5, goal)
    got = cost_to_go(cost, 0.5, goal)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert got[goal] == 0.0
    assert np.isinf(got[~np.isfinite(cost)]).all()


def test_walled_off_cells_are_unreachable_and_diagonals_cost_sqrt2():
    cost = np.ones((5, 5))
    cost[:, 2] = np.inf  # a wall splits the map
    graph = CostToGoGraph(cost, 1.0)
    value = graph.cost_to_go((0, 0))
    assert np.isinf(value[:, 3:]).all()
    assert value[1, 1] == pytest.approx(np.sqrt(2))
    assert value[4, 0] == pytest.approx(4.0)


def test_lethal_or_outside_goal_is_rejected():
    cost = np.ones((3, 3))
    cost[1, 1] = np.inf
    graph = CostToGoGraph(cost, 1.0)
    with pytest.raises(ValueError, match="lethal"):
        graph.cost_to_go((1, 1))
    with pytest.raises(ValueError, match="outside"):
        graph.cost_to_go((3, 0))
