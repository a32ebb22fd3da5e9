"""The paper's 17 per-seed features, checked value by value on the known scene."""

import numpy as np
import pytest

from toolbox.manipulation.features import (
    N_SEED_FEATURES,
    SEED_FEATURE_NAMES,
    context_features,
    seed_features,
    whole_seed_features,
)
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.seeds.library import build_library, straight_line


@pytest.fixture(scope="module")
def library(known_scene, small_config, kin):
    scene, _ = known_scene
    return build_library(small_config.seeds, scene.q_start, scene.q_goal, kin.q_lower, kin.q_upper)


def test_seventeen_features_per_seed(known_scene, library, kin):
    scene, _ = known_scene
    F = seed_features(kin, library, scene.q_goal, scene.obstacle_set())
    assert F.shape == (len(library), N_SEED_FEATURES) == (4, 17)
    assert len(SEED_FEATURE_NAMES) == 17
    assert np.all(np.isfinite(F))


def test_feature_values(known_scene, library, kin):
    scene, _ = known_scene
    boxes = scene.obstacle_set()
    F = seed_features(kin, library, scene.q_goal, boxes)
    for seed, row in zip(library, F):
        path = seed.waypoints
        assert row[0] == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        tool = kin.tool_positions(path)
        assert row[1] == pytest.approx(np.linalg.norm(np.diff(tool, axis=0), axis=1).sum())
        np.testing.assert_allclose(row[2:5], kin.tool_positions(seed.explore[None])[0])
        np.testing.assert_allclose(row[8:12], seed.explore[:4])
        np.testing.assert_allclose(row[12:16], scene.q_goal[:4])
        assert row[16] in (0.0, 0.5, 1.0)
    # the middle quarter point of a straight line is its midpoint
    line = straight_line(scene.q_start, scene.q_goal, 25)
    row = seed_features(kin, [line], scene.q_goal, boxes)[0]
    mid = 0.5 * (scene.q_start + scene.q_goal)
    assert row[6] == pytest.approx(clearance(kin, mid, boxes)[0])
    assert row[6] < 0.0, "the known scene's box sits on the straight line"


def test_whole_seed_features_measure_every_waypoint(known_scene, library, kin):
    scene, _ = known_scene
    boxes = scene.obstacle_set()
    line = straight_line(scene.q_start, scene.q_goal, 25)
    W = whole_seed_features(kin, [line, *library], boxes)
    assert W.shape == (len(library) + 1, 3) and np.all(np.isfinite(W))
    for seed, (smallest, penetration, fraction) in zip([line, *library], W):
        c = clearance(kin, seed.waypoints, boxes)
        assert smallest == c.min() and fraction == np.mean(c < 0)
        assert penetration == pytest.approx(np.maximum(-c, 0).sum())
    assert W[0, 0] < 0 and W[0, 1] > 0 and 0 < W[0, 2] < 1  # the box sits on the straight line
    assert whole_seed_features(kin, [], boxes).shape == (0, 3)


def test_the_option_adds_three_columns_and_enters_the_key_only_when_set():
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.config_key import config_for_key
    from toolbox.manipulation.domain import ManipulationDomain

    base = '{"seeds": {"n_left": 1, "n_right": 1, "n_waypoints": 16}'
    plain = ManipulationConfig.model_validate_json(base + "}")
    more = ManipulationConfig.model_validate_json(base + ', "features": {"seed_clearance": true}}')
    assert "features" not in config_for_key(plain)
    assert config_for_key(more)["features"] == {"seed_clearance": True}
    a, b = ManipulationDomain(plain, random_seed=3), ManipulationDomain(more, random_seed=3)
    scene = a.environment("train", 0, np.random.SeedSequence(4))
    fa, fb = a.features(scene), b.features(scene)
    np.testing.assert_array_equal(fb.F[:, :17], fa.F)
    np.testing.assert_array_equal(fb.X, fa.X)
    np.testing.assert_array_equal(fb.F[:, 17:], whole_seed_features(
        a._kin, a.seeds(scene).library, scene.obstacle_set()))


def test_left_and_right_seeds_disagree_on_the_side_feature(known_scene, library, kin):
    scene, _ = known_scene
    same = seed_features(kin, library, scene.q_goal, scene.obstacle_set())[:, 16]
    sides = np.array([s.side for s in library])
    assert not np.all(same == 0.5), "the known scene's goal must have a definite elbow side"
    assert set(same[sides > 0]) != set(same[sides < 0])


def test_context_vector_is_finite_and_fixed_length(known_scene, kin):
    scene, _ = known_scene
    line = straight_line(scene.q_start, scene.q_goal, 24)
    X = context_features(kin, np.array(scene.target.center_m), scene.q_start, scene.q_goal,
                         line, scene.obstacle_set())
    assert X.shape == (3 + 7 + 7 + 1 + 17 + 18,)
    assert np.all(np.isfinite(X))
