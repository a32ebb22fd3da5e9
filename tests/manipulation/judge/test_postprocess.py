"""The shared post-processing: certified, deterministic shortcuts and TOPPRA timing, which is
never above the rest-to-rest timing of the certified path and never below its velocity bound."""

from itertools import pairwise

import numpy as np
import pytest

from toolbox.manipulation.optimize import chomp
from toolbox.manipulation.judge import postprocess as postprocessing
from toolbox.manipulation.judge import timing
from toolbox.manipulation.judge.certify import Certifier, certify
from toolbox.manipulation.judge.collision import execution_time_s
from toolbox.manipulation.judge.config import CertificationConfig, PostprocessConfig
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.judge.postprocess import (
    acceleration_limits,
    blended_path,
    postprocess,
    shortcut,
    stream_seed,
    toppra_duration,
    velocity_limits,
)
from toolbox.manipulation.seeds.library import straight_line

BRUTE_STEP_RAD = 0.0005


@pytest.fixture(scope="module")
def chomped(known_scene, small_config, kin):
    scene, model = known_scene
    line = straight_line(scene.q_start, scene.q_goal, small_config.seeds.n_waypoints)
    result = chomp.optimize(line.waypoints, kin, scene.obstacle_set(), ChompConfig(max_iterations=60))
    assert certify(model, result.trajectory).success
    return result.trajectory


def test_shortcuts_are_certified_deterministic_and_save_time(known_scene, chomped):
    scene, model = known_scene
    runs = []
    for _ in range(2):
        certifier = Certifier(model, CertificationConfig())
        certify(certifier, chomped)
        rng = np.random.default_rng(stream_seed(3, scene.key, "straight_line"))
        runs.append(shortcut(certifier, chomped, rng, PostprocessConfig()))
        # every edge of the result is on a proven segment: the final certificate costs nothing
        final = certify(certifier, runs[-1][0])
        assert final.success and final.queries == 0
    (path, taken), (again, _) = runs
    np.testing.assert_array_equal(path, again)
    assert taken > 0 and len(path) < len(chomped)
    np.testing.assert_array_equal(path[[0, -1]], chomped[[0, -1]])
    assert execution_time_s(path) < execution_time_s(chomped)
    # independent check of the shortcut path: a fresh checker, 0.0005 rad steps
    from toolbox.manipulation.robot.plant import build_scene_model

    brute = build_scene_model(scene.to_sdf(), BRUTE_STEP_RAD).checker
    assert all(brute.CheckEdgeCollisionFree(a, b) for a, b in zip(path[:-1], path[1:]))


def test_stream_seeds_depend_on_names_only():
    a = stream_seed(7, "test/3", "left_02").generate_state(2)
    assert np.array_equal(a, stream_seed(7, "test/3", "left_02").generate_state(2))
    assert not np.array_equal(a, stream_seed(7, "test/3", "left_03").generate_state(2))
    assert not np.array_equal(a, stream_seed(7, "test/4", "left_02").generate_state(2))


def test_a_straight_edge_is_timed_in_closed_form(known_scene):
    """One straight edge from rest to rest: the time-optimal profile is a trapezoid (or a
    triangle) in the path speed, limited by the tightest joint."""
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    qa = scene.q_start
    qb = qa + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    config = PostprocessConfig()
    measured = toppra_duration(certifier, np.stack([qa, 0.5 * (qa + qb), qb]), config)
    delta = np.abs(qb - qa)
    moving = delta > 0
    v = np.min(np.asarray(model.plant.GetVelocityUpperLimits())[moving] / delta[moving])
    a = np.min(acceleration_limits(model.plant, config.acceleration_limit_rad_s2)[moving]
               / delta[moving])
    exact = 2 * np.sqrt(1 / a) if v * v / a >= 1 else 1 / v + v / a
    assert measured.seconds == pytest.approx(exact, rel=1e-12) and measured.bounded == 0


def _samples(part, count=400):
    s = np.linspace(part.path.start_time(), part.path.end_time(), count)
    return np.array([part.path.value(t).ravel() for t in s])


def test_blended_path_stays_certified_and_is_faster_than_stopping(known_scene, chomped):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    config = PostprocessConfig()
    parts = blended_path(certifier, chomped, config)
    assert parts and all(part.path is not None for part in parts)
    # the parts run from the path's start to its goal, each from rest where the last stopped
    np.testing.assert_array_equal(parts[0].vertices[0], chomped[0])
    np.testing.assert_array_equal(parts[-1].vertices[-1], chomped[-1])
    for before, after in pairwise(parts):
        np.testing.assert_array_equal(before.vertices[-1], after.vertices[0])
    q = np.vstack([_samples(part, 4000) for part in parts])
    np.testing.assert_allclose(q[[0, -1]], chomped[[0, -1]], atol=1e-9)
    from toolbox.manipulation.robot.plant import build_scene_model

    brute = build_scene_model(scene.to_sdf(), BRUTE_STEP_RAD).checker
    assert all(brute.CheckEdgeCollisionFree(a, b) for a, b in pairwise(q))
    for part in parts:  # C¹ at unit speed: the derivative is continuous and never vanishes
        for t in part.path.get_segment_times()[1:-1]:
            left = part.path.EvalDerivative(t - 1e-9, 1).ravel()
            right = part.path.EvalDerivative(t + 1e-9, 1).ravel()
            np.testing.assert_allclose(left, right, atol=1e-5)
        speed = [np.linalg.norm(part.path.EvalDerivative(t, 1)) for t in
                 np.linspace(part.path.start_time(), part.path.end_time(), 200)]
        assert min(speed) > 0.1
    # blends let the arm keep moving through corners: faster than stopping at every vertex,
    # which is the rest-to-rest timing exactly
    blended = toppra_duration(certifier, chomped, config)
    stopping = toppra_duration(certifier, chomped, config.model_copy(
        update={"blend_fraction": 1e-9}))
    v = velocity_limits(model.plant)
    a = acceleration_limits(model.plant, config.acceleration_limit_rad_s2)
    assert stopping.seconds == pytest.approx(_rest_to_rest_s(chomped, v, a), rel=1e-12)
    assert stopping.bounded == 0
    assert np.isfinite(blended.seconds) and blended.seconds < stopping.seconds


def _rest_to_rest_s(path, v, a):
    return sum(m.duration for m in timing.motions(path, v, a))


def _velocity_bound_s(parts, v):
    """The time along the blended path at the joint velocity limits alone, summed over short
    chords (each joint's change over a chord at its limit): no timing can be faster."""
    total = 0.0
    for part in parts:
        q = part.vertices if part.path is None else _samples(part)
        total += float(np.sum(np.max(np.abs(np.diff(q, axis=0)) / v, axis=1)))
    return total


#: two edges meeting at a corner (as a shortcut leaves them), joint steps in rad
CORNER_IN = np.array([-0.0211, -0.0071, 0.0226, -0.0334, -0.0331, 0.0169, 0.0521])
CORNER_OUT = np.array([-0.0013, 0.0076, -0.0059, -0.0037, -0.0096, 0.0031, -0.0041])


def _pathological(q0):
    d1 = np.array([0.3, -0.2, 0.1, 0.4, 0.0, 0.2, -0.3])
    d2 = np.array([-0.2, 0.3, 0.2, -0.1, 0.3, 0.0, 0.2])
    back = -d1 / np.linalg.norm(d1)
    side = d2 - (d2 @ back) * back
    side /= np.linalg.norm(side)
    turn = np.deg2rad(0.1)  # a 179.9° turn: the path nearly retraces its edge
    q1 = q0 + d1
    return {
        "near-duplicate vertices (1e-9 rad)": np.stack([q0, q1, q1 + 1e-9, q1 + d2]),
        "near-duplicate vertices (1e-5 rad)": np.stack([q0, q1, q1 + 1e-5, q1 + d2]),
        "sharp corner": np.stack([q0, q1, q1 + 0.4 * (np.cos(turn) * back + np.sin(turn) * side)]),
        "zero-length edge": np.stack([q0, q1, q1, q1 + d2]),
        "short corner": np.stack([q0, q0 + CORNER_IN, q0 + CORNER_IN + CORNER_OUT]),
        "short corner, x5": np.stack([q0, q0 + 5 * CORNER_IN, q0 + 5 * (CORNER_IN + CORNER_OUT)]),
    }


@pytest.mark.parametrize("blend_fraction", [0.45, 1e-9])
def test_pathological_paths_are_timed_within_the_velocity_and_rest_to_rest_bounds(
        known_scene, blend_fraction):
    """Near-duplicate vertices, a sharp corner, a zero-length edge, a short corner, blended or
    stopped at: a finite duration, at least the velocity bound of the path timed, at most the
    rest-to-rest timing of the certified path. (Timed as one curve with a zero-speed point at
    each stop, the short corners took TOPPRA 1e5–5e6 s.)"""
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    config = PostprocessConfig(blend_fraction=blend_fraction)
    v = velocity_limits(model.plant)
    a = acceleration_limits(model.plant, config.acceleration_limit_rad_s2)
    for name, path in _pathological(scene.q_start).items():
        measured = toppra_duration(certifier, path, config)
        upper = _rest_to_rest_s(path, v, a)
        lower = _velocity_bound_s(blended_path(certifier, path, config), v)
        assert np.isfinite(measured.seconds), name
        assert lower <= measured.seconds <= upper * (1 + 1e-12), (name, lower, measured, upper)
        if blend_fraction < 1e-6:  # every corner a stop: each part one straight motion, exact
            assert measured.seconds == pytest.approx(upper, rel=1e-12) and not measured.bounded


def test_a_stop_splits_the_path_into_parts_from_rest_to_rest(known_scene):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    path = _pathological(scene.q_start)["near-duplicate vertices (1e-9 rad)"]
    parts = blended_path(certifier, path, PostprocessConfig())
    # the 1e-9 rad edge leaves no room for a blend: a stop at both of its ends
    assert [len(part.vertices) for part in parts] == [2, 2, 2]
    assert all(part.path is None for part in parts)
    # collinear vertices are no corner: one straight motion
    q0 = scene.q_start
    line = np.stack([q0, q0 + 0.1, q0 + 0.3])
    (part,) = blended_path(certifier, line, PostprocessConfig())
    assert part.path is None and len(part.vertices) == 3


def test_toppra_above_the_rest_to_rest_timing_is_replaced_and_counted(known_scene, chomped,
                                                                       monkeypatch):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    config = PostprocessConfig()
    v = velocity_limits(model.plant)
    a = acceleration_limits(model.plant, config.acceleration_limit_rad_s2)
    timed = toppra_duration(certifier, chomped, config)
    assert timed.bounded == 0 and timed.seconds < _rest_to_rest_s(chomped, v, a)
    n_parts = sum(part.path is not None for part in blended_path(certifier, chomped, config))
    for answer in (None, 1e6):  # TOPPRA failing, or finding a crawl
        monkeypatch.setattr(postprocessing, "_toppra", lambda *args, found=answer: found)
        bounded = toppra_duration(certifier, chomped, config)
        assert bounded.seconds == pytest.approx(_rest_to_rest_s(chomped, v, a), rel=1e-12)
        assert bounded.bounded == n_parts
        result = postprocess(certifier, chomped, stream_seed(3, scene.key, "x"), config, 1.0)
        assert result.arrays()["toppra_raw_bounded"][0] == n_parts
        assert result.toppra_s <= _rest_to_rest_s(result.trajectory, v, a) * (1 + 1e-12)


def test_postprocess_records_both_durations(known_scene, chomped):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    certify(certifier, chomped)
    result = postprocess(certifier, chomped, stream_seed(3, scene.key, "x"), PostprocessConfig(), 1.0)
    arrays = result.arrays()
    assert set(arrays) == {"toppra_s", "toppra_raw_s", "proxy_raw_s", "toppra_bounded",
                           "toppra_raw_bounded"}
    assert all(arrays[k].shape == (1,) and np.isfinite(arrays[k][0]) and arrays[k][0] > 0
               for k in ("toppra_s", "toppra_raw_s", "proxy_raw_s"))
    assert result.proxy_raw_s == pytest.approx(execution_time_s(chomped))
    assert result.proxy_s <= result.proxy_raw_s
    off = postprocess(certifier, chomped, stream_seed(3, scene.key, "x"),
                      PostprocessConfig(shortcut=False, toppra=False), 1.0)
    assert off.proxy_s == pytest.approx(off.proxy_raw_s) and np.isnan(off.toppra_s)
