"""The seed library learned from complete-planner solutions: residuals, clustering, the file,
and seeds built from it in a new scene."""

from __future__ import annotations

import json

import numpy as np
import pytest

from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.seeds.data import learn, load, residuals, save
from toolbox.manipulation.seeds.library import build_library, seed_ids

NAMES = [f"j{i}" for i in range(3)]


def _problems(rng, n=40):
    """Paths that bulge up in joint 0 (first half of the problems) or down in joint 2."""
    out = []
    for i in range(n):
        a = rng.uniform(-1, 1, 3)
        b = a + np.array([0.0, 1.5, 0.0])  # the bumps are across the line: at half its length
        bump = np.array([0.8, 0, 0]) if i % 2 == 0 else np.array([0, 0, -0.6])
        mid = 0.5 * (a + b) + bump
        out.append((a, b, np.stack([a, mid, b])))
    return out


def test_residuals_of_a_straight_path_are_zero_and_of_a_bent_one_its_bend():
    a, b = np.zeros(3), np.ones(3)
    f = np.array([0.25, 0.5, 0.75])
    np.testing.assert_allclose(residuals(a, b, np.stack([a, b]), f), 0.0, atol=1e-12)
    b = np.array([2.0, 0.0, 0.0])  # legs of equal length: the bend is at half the arc length
    bent = residuals(a, b, np.stack([a, [1.0, 1.0, 0.0], b]), np.array([0.5]))
    np.testing.assert_allclose(bent, [[0.0, 1.0, 0.0]], atol=1e-12)


def test_clusters_recover_the_two_kinds_of_paths_and_the_file_round_trips(tmp_path):
    fractions, centres, sizes = learn(_problems(np.random.default_rng(0)), 2, 3)
    assert list(sizes) == [20, 20]
    up, down = sorted(centres[:, 1], key=lambda c: -c[0])  # the middle knot of each seed
    assert up[0] > 0.4 and abs(up[2]) < 0.2 and down[2] < -0.3 and abs(down[0]) < 0.2
    path = save(tmp_path / "lib.json", fractions, centres, sizes, NAMES, {"scenario": "t"})
    f2, c2, sha = load(path, NAMES)
    np.testing.assert_allclose(c2, centres, atol=1e-9)
    assert len(sha) == 64
    with pytest.raises(ValueError, match="made for joints"):
        load(path, ["a", "b", "c"])
    doc = json.loads(path.read_text())
    doc["residuals_rad"][0][0][0] = None
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="bad.json"):
        load(tmp_path / "bad.json", NAMES)
    with pytest.raises(ValueError, match="cannot make 50 seeds"):
        learn(_problems(np.random.default_rng(1), n=10), 50, 3)


def test_seeds_from_a_library_run_start_knots_goal_in_a_new_scene():
    fractions = np.array([0.25, 0.5, 0.75])
    centres = np.zeros((2, 3, 3))
    centres[1, 1] = [0.0, 0.3, 0.0]
    config = SeedLibraryConfig(n_left=0, n_right=0, n_direct=1, n_waypoints=9)
    q_start, q_goal = np.zeros(3), np.array([1.0, 0.0, 0.0])
    lo, hi = -np.full(3, 3.0), np.full(3, 3.0)
    seeds = build_library(config, q_start, q_goal, lo, hi, (None, None), (fractions, centres))
    assert [s.action_id for s in seeds] == seed_ids(config, 2) == ["direct_00", "data_00", "data_01"]
    data = seeds[2]
    np.testing.assert_allclose(data.vertices[[0, -1]], [q_start, q_goal])
    np.testing.assert_allclose(data.vertices[2], [0.5, 0.3, 0.0])
    np.testing.assert_allclose(seeds[1].vertices[1:-1, 0], fractions)


def test_the_evaluation_key_follows_the_library_file_content_not_its_place(tmp_path, small_config):
    from toolbox.manipulation.domain import ManipulationDomain

    names = [f"iiwa_joint_{i}" for i in range(1, 8)]
    fractions, centres = np.array([0.5]), np.zeros((2, 1, 7))
    keys = []
    for folder, shift in (("a", 0.0), ("b", 0.0), ("c", 0.1)):
        (tmp_path / folder).mkdir()
        path = save(tmp_path / folder / "lib.json", fractions, centres + shift, [1, 1], names, {})
        config = small_config.model_copy(update={"seeds": small_config.seeds.model_copy(
            update={"library_file": str(path)})})
        domain = ManipulationDomain(config, random_seed=0)
        assert domain.action_ids()[-2:] == ["data_00", "data_01"]
        keys.append(json.dumps(domain.evaluation_key(), sort_keys=True))
    assert keys[0] == keys[1] != keys[2]


def test_a_saved_model_carries_its_library_file(tmp_path, small_config):
    """The bundle keeps a copy of the library and names it relatively: it loads after the
    original moved away, and a changed copy is refused."""
    from toolbox.model import Planner, _manifest, save_bundle
    from toolbox.registry import build_domain
    from toolbox.scenario import Scenario

    names = [f"iiwa_joint_{i}" for i in range(1, 8)]
    original = save(tmp_path / "lib.json", np.array([0.5]), np.zeros((2, 1, 7)), [1, 1], names, {})
    config = small_config.model_copy(update={"seeds": small_config.seeds.model_copy(
        update={"library_file": str(original)})})
    scenario = Scenario.model_validate({"name": "bundled", "random_seed": 1, "train": 2, "test": 2, "slots": 1,
                                        "domain": config.model_dump(mode="json"),
                                        "methods": [{"kind": "static_greedy"}]})
    domain = build_domain(scenario.domain, scenario.random_seed)
    folder = tmp_path / "run" / "model"
    save_bundle(folder, scenario, domain, [], None)
    original.unlink()
    manifest = _manifest(folder)
    assert manifest["scenario"]["domain"]["seeds"]["library_file"] == "data_seeds_library_file.json"
    planner = Planner(folder, manifest, {"name": "none"}, None)
    assert planner.domain.action_ids() == domain.action_ids()
    assert planner.domain.evaluation_key() == domain.evaluation_key()
    (folder / "data_seeds_library_file.json").write_text("{}")
    with pytest.raises(ValueError, match="checksum mismatch"):
        _ = Planner(folder, manifest, {"name": "none"}, None).scenario
