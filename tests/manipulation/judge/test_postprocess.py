"""The shared post-processing: certified, deterministic shortcuts and TOPPRA timing."""

import numpy as np
import pytest

from toolbox.manipulation.optimize import chomp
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


def test_toppra_times_a_straight_edge_like_the_closed_form(known_scene):
    """One straight edge from rest to rest: the time-optimal profile is a trapezoid (or a
    triangle) in the path speed, limited by the tightest joint."""
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    qa = scene.q_start
    qb = qa + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    config = PostprocessConfig()
    measured = toppra_duration(certifier, np.stack([qa, qb]), config)
    delta = np.abs(qb - qa)
    moving = delta > 0
    v = np.min(np.asarray(model.plant.GetVelocityUpperLimits())[moving] / delta[moving])
    a = np.min(acceleration_limits(model.plant, config.acceleration_limit_rad_s2)[moving]
               / delta[moving])
    exact = 2 * np.sqrt(1 / a) if v * v / a >= 1 else 1 / v + v / a
    assert measured == pytest.approx(exact, rel=0.06)
    assert measured >= exact * (1 - 1e-3)  # never faster than possible


def test_blended_path_stays_certified_and_is_faster_than_stopping(known_scene, chomped):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    config = PostprocessConfig()
    built = blended_path(certifier, chomped, config)
    assert built is not None
    pp, marks, stops = built
    s = np.linspace(pp.start_time(), pp.end_time(), 4000)
    q = np.array([pp.value(t).ravel() for t in s])
    np.testing.assert_allclose(q[[0, -1]], chomped[[0, -1]], atol=1e-9)
    from toolbox.manipulation.robot.plant import build_scene_model

    brute = build_scene_model(scene.to_sdf(), BRUTE_STEP_RAD).checker
    assert all(brute.CheckEdgeCollisionFree(a, b) for a, b in zip(q[:-1], q[1:]))
    # C¹: the path's derivative is continuous across its breaks
    for t in pp.get_segment_times()[1:-1]:
        left = pp.EvalDerivative(t - 1e-9, 1).ravel()
        right = pp.EvalDerivative(t + 1e-9, 1).ravel()
        np.testing.assert_allclose(left, right, atol=1e-5)
    # blends let the arm keep moving through corners: faster than stopping at every vertex
    blended = toppra_duration(certifier, chomped, config)
    stopping = toppra_duration(certifier, chomped, config.model_copy(
        update={"blend_fraction": 1e-9}))
    assert np.isfinite(blended) and blended < stopping


def test_postprocess_records_both_durations(known_scene, chomped):
    scene, model = known_scene
    certifier = Certifier(model, CertificationConfig())
    certify(certifier, chomped)
    result = postprocess(certifier, chomped, stream_seed(3, scene.key, "x"), PostprocessConfig(), 1.0)
    arrays = result.arrays()
    assert set(arrays) == {"toppra_s", "toppra_raw_s", "proxy_raw_s"}
    assert all(a.shape == (1,) and np.isfinite(a[0]) and a[0] > 0 for a in arrays.values())
    assert result.proxy_raw_s == pytest.approx(execution_time_s(chomped))
    assert result.proxy_s <= result.proxy_raw_s
    off = postprocess(certifier, chomped, stream_seed(3, scene.key, "x"),
                      PostprocessConfig(shortcut=False, toppra=False), 1.0)
    assert off.proxy_s == pytest.approx(off.proxy_raw_s) and np.isnan(off.toppra_s)
