"""Green–Kelly ordering: each next path is the farthest (max–min) from those chosen."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from toolbox.navigation.config import LibraryConfig
from toolbox.navigation.green_kelly import green_kelly_order, path_distance_matrix
from toolbox.navigation.library import build_library


def check_max_min(points: np.ndarray, order: np.ndarray, depth: int) -> None:
    distances = path_distance_matrix(points)
    assert sorted(order.tolist()) == list(range(points.shape[0]))
    assert order[0] == int(np.argmin(distances.sum(axis=1)))
    for k in range(1, depth):
        nearest = distances[:, order[:k]].min(axis=1)
        nearest[order[:k]] = -np.inf
        assert nearest[order[k]] == nearest.max()


def test_distance_matrix_is_a_mean_pointwise_distance():
    points = np.zeros((2, 3, 2))
    points[1, :, 1] = [0.0, 1.0, 2.0]
    distances = path_distance_matrix(points)
    np.testing.assert_allclose(distances, [[0.0, 1.0], [1.0, 0.0]])


def test_library_order_is_max_min():
    library = build_library(LibraryConfig(length_m=5.0, n_curvature_levels=23), 0.5)
    order = green_kelly_order(library.points_m)
    check_max_min(library.points_m, order, depth=40)
    # the first path is the straightest: the medoid of a symmetric library
    assert np.abs(library.headings_rad[order[0], -1]) < 0.2


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(2, 12), st.just(4), st.just(2)),
              elements=st.floats(-5, 5)))
def test_max_min_on_random_paths(points):
    check_max_min(points, green_kelly_order(points), depth=points.shape[0])
