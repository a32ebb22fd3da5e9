"""The rest-to-rest timing of a certified path: known durations of the trapezoid and the
triangle, collinear edges as one motion, every position on the path, limits respected."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.manipulation.judge import timing


def _on_path(points, vertices):
    """The largest ∞-norm distance of ``points`` from the polyline through ``vertices``."""
    a, d = vertices[:-1], np.diff(vertices, axis=0)
    t = np.einsum("pij,ij->pi", points[:, None] - a[None], d) / np.einsum("ij,ij->i", d, d)
    foot = a[None] + np.clip(t, 0.0, 1.0)[..., None] * d[None]
    return float(np.abs(points[:, None] - foot).max(axis=2).min(axis=1).max())


def test_a_long_edge_is_a_trapezoid_and_a_short_one_a_triangle():
    v, a = np.array([1.0, 2.0]), np.array([4.0, 4.0])
    long = timing.motions(np.array([[0.0, 0.0], [3.0, 0.0]]), v, a)
    # accelerate 0.25 s to 1 rad/s (0.125 rad), coast 2.75 rad, decelerate 0.25 s
    assert len(long) == 1 and long[0].duration == pytest.approx(0.25 + 2.75 + 0.25)
    short = timing.motions(np.array([[0.0, 0.0], [0.0, 0.25]]), v, a)
    # the velocity limit (2 rad/s) is never reached: 0.25 s up to 1 rad/s, 0.25 s down
    assert short[0].t_coast == 0.0 and short[0].duration == pytest.approx(0.5)
    unlimited = timing.motions(np.array([[0.0, 0.0], [3.0, 0.0]]), np.full(2, np.inf), a)
    assert unlimited[0].duration == pytest.approx(2 * np.sqrt(2 * 1.5 / 4.0))  # 1.5 rad = a t²/2


def test_collinear_edges_are_one_motion_and_a_corner_a_stop():
    v, a = np.ones(2), np.ones(2)
    line = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 2.0], [2.0, 3.0]])
    found = timing.motions(line, v, a)
    assert [(list(m.start), list(m.end)) for m in found] == [([0, 0], [2, 2]), ([2, 2], [2, 3])]
    times, positions, velocities = timing.sample(line, found, period_s=0.01)
    assert times[-1] == pytest.approx(sum(m.duration for m in found))
    assert _on_path(positions, line[[0, 1, 3, 4]]) <= 1e-12  # the repeated vertex left out
    corner = np.flatnonzero(np.all(positions == [2.0, 2.0], axis=1))
    assert len(corner) == 1 and not velocities[corner[0]].any()  # the arm stops at the corner
    assert np.all(np.abs(velocities) <= v + 1e-12)
    assert np.array_equal(positions[0], line[0]) and np.array_equal(positions[-1], line[-1])


def test_the_hermite_knots_are_the_phase_boundaries_of_the_motion():
    path = np.array([[0.0, 0.0, 0.0], [1.0, -0.5, 0.2], [0.5, 0.5, 0.5]])
    found = timing.motions(path, np.array([0.8, 1.0, 2.0]), np.array([2.0, 3.0, 1.0]))
    times, positions, velocities = timing.hermite_knots(found)
    assert np.all(np.diff(times) > 0) and times[0] == 0.0
    assert len(times) == 1 + sum(len(m.breaks()) - 1 for m in found)
    t, p, v = timing.sample(path, found, period_s=0.05)
    for time, q, qd in zip(times, positions, velocities):
        k = int(np.argmin(np.abs(t - time)))
        assert t[k] == pytest.approx(time, abs=1e-12)
        np.testing.assert_allclose([q, qd], [p[k], v[k]], atol=1e-12)


def test_a_path_that_does_not_move_has_no_motion():
    still = np.array([[0.5, 0.5], [0.5, 0.5]])
    assert timing.motions(still, np.ones(2), np.ones(2)) == []
    times, positions, velocities = timing.sample(still, [])
    assert times.tolist() == [0.0] and positions.tolist() == [[0.5, 0.5]] and not velocities.any()
