"""The rover loop: reaching the goal on an easy map, failures charged, not dropped."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.navigation.config import FailurePenaltyConfig, LibraryConfig, RoverConfig
from toolbox.navigation.cost_to_go import CostToGoGraph
from toolbox.navigation.domain import NavigationDomain
from toolbox.navigation.library import PathCoster, build_library
from toolbox.navigation.rover import run_rover
from toolbox.navigation.map_files import TerrainMap

from .helpers import small_config


def easy_config():
    return small_config(map={"kind": "procedural", "size_cells": 64,
                             "vegetation": {"classes": ["grass"], "fractions": [1.0]},
                             "roads": {"count": 0}, "obstacles": [],
                             "n_train_maps": 1, "n_test_maps": 1})


def test_rover_reaches_its_goal_on_an_easy_map():
    domain = NavigationDomain(easy_config(), random_seed=5)
    grass = next(c.cost_per_m for c in domain.config.terrain_classes if c.name == "grass")
    radius = domain.config.rover.goal_radius_m
    result = domain.closed_loop("test", [0, 1, 2], {}, n_slots=10)
    for run in result["runs"]:
        start, goal = np.array(run["start_pose"][:2]), np.array(run["goal_m"])
        for name, outcome in run["results"].items():
            path = np.array(outcome["path_m"])
            assert outcome["success"] and outcome["status"] == "goal", name
            np.testing.assert_allclose(path[0], start, atol=0.01)
            assert np.hypot(*(path[-1] - goal)) <= radius + 0.01
            assert outcome["traversal_cost"] == outcome["driven_cost"]
            assert outcome["traversal_cost"] >= grass * (np.hypot(*(goal - start)) - radius) - 1e-6
            assert 0 < outcome["steps"] <= domain.config.rover.max_steps


def _walled(cost_wall_col: int):
    cost = np.full((40, 40), 2.0)
    cost[5:35, cost_wall_col] = np.inf
    terrain = TerrainMap(overhead_rgb=np.zeros((40, 40, 3), np.uint8), cost_per_m=cost,
                         class_map=None, class_names=(), cell_size_m=0.5)
    library = build_library(LibraryConfig(length_m=5.0, n_curvature_levels=23), 0.5)
    coster = PathCoster(library, terrain)
    goal_xy = np.array([16.0, 10.0])
    ctg = CostToGoGraph(cost, 0.5).cost_to_go(tuple(reversed(terrain.cell_of(goal_xy))))
    return library, coster, coster.goal_field(goal_xy, 1.0, ctg)


def test_stuck_run_is_a_failure_charged_with_scaled_cost_to_go():
    library, coster, goal = _walled(22)  # wall at x = 11 m, 1 m ahead of the start
    straight = np.array([int(np.argmin(np.abs(library.curvatures_per_m).sum(axis=1)))])
    start = np.array([10.0, 10.0, 0.0])
    penalty = FailurePenaltyConfig(run_cost_to_go_factor=2.0)
    result = run_rover(coster, goal, start, lambda pose, step: straight, RoverConfig(), penalty)
    assert not result.success and result.status == "stuck" and result.steps == 0
    remaining = coster.cost_to_go_at(goal, start[:2])
    assert np.isfinite(remaining) and result.traversal_cost == pytest.approx(2.0 * remaining)


def test_step_limit_run_is_charged_what_it_drove_plus_the_penalty():
    library, coster, goal = _walled(22)
    everything = np.arange(library.n_paths)
    rover = RoverConfig(max_steps=3, min_start_goal_distance_m=0.0)
    result = run_rover(coster, goal, np.array([10.0, 10.0, np.pi]), lambda p, s: everything,
                       rover, FailurePenaltyConfig(run_cost_to_go_factor=3.0))
    assert not result.success and result.status == "step_limit" and result.steps == 3
    assert result.driven_cost > 0
    assert result.traversal_cost == pytest.approx(result.driven_cost + 3.0 * result.remaining_cost_to_go)
    assert len(result.chosen) == 3 and result.poses.shape == (4, 3)
