"""NavigationDomain against the Domain protocol: shapes, determinism, no NaN, closed loop."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

from toolbox.domain import Domain, Evaluation
from toolbox.navigation.domain import BUILTIN_POLICIES, NavigationDomain, RoverState
from toolbox.report.closed_loop import closed_loop_section

from .helpers import small_config, write_png


@pytest.fixture(scope="module")
def domain():
    return NavigationDomain(small_config(), random_seed=11)


def test_satisfies_the_protocol(domain):
    assert isinstance(domain, Domain)
    ids = domain.action_ids()
    assert len(ids) == len(set(ids)) == domain.library.n_paths >= 500
    assert domain.reference_ids() == []
    key = domain.evaluation_key()
    assert json.loads(json.dumps(key)) == key
    other = NavigationDomain(small_config(rover={"goal_radius_m": 1.5}), random_seed=11)
    assert other.evaluation_key() != key


def test_environments_are_deterministic_and_picklable(domain):
    seed = np.random.SeedSequence(0)
    states = [domain.environment("train", i, seed) for i in range(8)]
    again = NavigationDomain(small_config(), random_seed=11)
    assert [again.environment("train", i, seed) for i in range(8)] == states
    assert len({s.pose for s in states}) > 4
    assert pickle.loads(pickle.dumps(states[3])) == states[3]
    terrain = domain.terrain("train", states[0].map_index)
    for state in states:
        row, col = terrain.cell_of(np.array(state.pose[:2]))
        assert not terrain.lethal[row, col]
    with pytest.raises(ValueError, match="unknown split 'val'"):
        domain.environment("val", 0, seed)


def test_evaluations_and_features_have_the_right_shapes(domain):
    state = domain.environment("train", 2, np.random.SeedSequence(0))
    ids = domain.action_ids()
    evaluations = domain.evaluate(state, ids)
    assert len(evaluations) == len(ids) and all(isinstance(e, Evaluation) for e in evaluations)
    costs = np.array([e.cost for e in evaluations])
    success = np.array([e.success for e in evaluations])
    assert np.isfinite(costs).all() and success.any()
    if (~success).any():
        assert costs[~success].min() > costs[success].max()
    assert {e.status for e in evaluations} <= {"ok", "goal", "lethal", "end_cut_off"}
    subset = domain.evaluate(state, [ids[7], ids[3]])
    assert [e.cost for e in subset] == [costs[7], costs[3]]
    # a fresh domain (a worker process) evaluates a state without replaying its run
    worker = NavigationDomain(small_config(), random_seed=11)
    assert [e.cost for e in worker.evaluate(state, ids[:5])] == list(costs[:5])
    x = domain.features(state).X
    assert x.shape == (domain.n_features,) == (3 * 25 + 3,) and np.isfinite(x).all()
    with pytest.raises(ValueError, match="unknown action id 'nope'"):
        domain.evaluate(state, ["nope"])


def test_paper_features_are_a_world_frame_histogram():
    domain = NavigationDomain(small_config(features={"kind": "paper", "patch_radius_m": 4.0}), 11)
    state = domain.environment("test", 0, np.random.SeedSequence(0))
    x = domain.features(state).X
    assert x.shape == (25,) and x.sum() == pytest.approx(1.0)
    turned = RoverState(state.split, state.map_index, (*state.pose[:2], state.pose[2] + 1.0),
                        state.goal_m)
    np.testing.assert_allclose(domain.features(turned).X, x)


def test_state_where_every_path_is_lethal_stays_finite(tmp_path):
    size = 48
    coded = np.zeros((size, size, 3), np.uint8)
    coded[..., 1] = 255  # grass
    rows, cols = np.mgrid[0:size, 0:size]
    ring = (np.hypot(rows - 12, cols - 12) >= 3) & (np.hypot(rows - 12, cols - 12) <= 9)
    coded[ring] = (0, 0, 255)  # water moat around an island
    overhead = np.where(ring[..., None], 60, 140).astype(np.uint8).repeat(3, axis=2)
    config = small_config(map={
        "kind": "class_map_files", "overhead_png": write_png(tmp_path / "o.png", overhead),
        "class_map_png": write_png(tmp_path / "c.png", coded),
        "legend": [{"colour_rgb": [0, 255, 0], "terrain": "grass"},
                   {"colour_rgb": [0, 0, 255], "terrain": "water"}]})
    domain = NavigationDomain(config, random_seed=0)
    island = RoverState("train", 0, (6.25, 6.25, 0.3), (20.25, 20.25))
    evaluations = domain.evaluate(island, domain.action_ids())
    costs = np.array([e.cost for e in evaluations])
    assert not any(e.success for e in evaluations)
    assert np.isfinite(costs).all() and np.all(costs == costs[0]) and costs[0] > 0
    assert np.isfinite(domain.features(island).X).all()
    # starts and goals of file maps stay in their split's columns
    train = domain.environment("train", 0, np.random.SeedSequence(0))
    test = domain.environment("test", 0, np.random.SeedSequence(0))
    assert train.pose[0] < 12.0 and train.goal_m[0] < 12.0
    assert test.pose[0] >= 12.0 and test.goal_m[0] >= 12.0


def test_closed_loop_runs_every_method_on_the_same_pairs(domain):
    n_paths = domain.library.n_paths
    policies = {"reversed": lambda features, n: np.arange(n_paths)[::-1]}
    result = domain.closed_loop("test", [0, 1], policies, n_slots=8)
    assert json.loads(json.dumps(result)) == result
    assert result["methods"] == ["reversed", *BUILTIN_POLICIES]
    assert [run["index"] for run in result["runs"]] == [0, 1]
    for run in result["runs"]:
        assert set(run["results"]) == set(result["methods"])
        for outcome in run["results"].values():
            assert {"traversal_cost", "driven_cost", "success", "status", "steps",
                    "remaining_cost_to_go", "path_m"} <= set(outcome)
            assert np.isfinite(outcome["traversal_cost"])
            np.testing.assert_allclose(outcome["path_m"][0], run["start_pose"][:2], atol=0.01)
    assert domain.closed_loop("test", [1], policies, n_slots=8)["runs"][0] == result["runs"][1]


def test_closed_loop_rejects_bad_policies(domain):
    with pytest.raises(ValueError, match="reserved"):
        domain.closed_loop("test", [0], {"oracle": lambda f, n: np.arange(3)}, n_slots=3)
    with pytest.raises(ValueError, match="outside"):
        domain.closed_loop("test", [0], {"bad": lambda f, n: np.array([10**6])}, n_slots=3)


def test_per_action_features_and_policy_states():
    domain = NavigationDomain(small_config(features={"kind": "rover_frame", "per_action": True}), 11)
    state = domain.environment("train", 0, np.random.SeedSequence(0))
    features = domain.features(state)
    assert features.F.shape == (domain.library.n_paths, 25 + 2)
    assert np.isfinite(features.F).all() and np.isfinite(features.X).all()
    np.testing.assert_allclose(features.F[:, :25].sum(axis=1), 1.0)
    assert np.all(np.abs(features.F[:, 25:]) <= 1.0 + 1e-9)

    seen = []

    def policy(f, n):
        seen.append(f.F.shape)
        return np.arange(domain.library.n_paths)

    states = domain.policy_states("train", [0, 1], policy, n_slots=5)
    per_run = domain.config.training_states.states_per_run
    assert len(states) == 2 * per_run and seen and seen[0] == features.F.shape
    assert [s.run_index for s in states] == [0] * per_run + [1] * per_run
    assert states[0].pose == domain.run_states("train", 0)[0].pose  # same start/goal pairs


def test_closed_loop_can_skip_builtins(domain):
    result = domain.closed_loop("test", [0], {}, n_slots=4, record_paths=False,
                                builtins=["green_kelly"])
    assert result["methods"] == ["green_kelly"]
    assert "path_m" not in result["runs"][0]["results"]["green_kelly"]
    with pytest.raises(ValueError, match="unknown built-in"):
        domain.closed_loop("test", [0], {}, n_slots=4, builtins=["greedy"])


def test_closed_loop_info_names_the_builtins_for_the_report(domain):
    info = domain.closed_loop_info
    assert info["baseline"] == domain.closed_loop_baseline == "green_kelly"
    assert set(info["display_names"]) == set(BUILTIN_POLICIES) == set(info["colours"])
    assert json.loads(json.dumps(info)) == info
    runs = domain.closed_loop("test", [0, 1], {}, n_slots=4, record_paths=False)
    entry = {"mean_cost": 1.0, "low": 0.5, "high": 1.5, "success_rate": 1.0}
    summary = {"runs": 2, "finished_by_all": 2, "baseline": domain.closed_loop_baseline,
               "methods": {m: entry for m in runs["methods"]}}
    page = closed_loop_section({"closed_loop": {"4": {**runs, "summary": summary}},
                                "closed_loop_info": info}, {})
    assert "mean traversal cost against the baseline" in page
    assert "N (trajectories costed per step)" in page and "<th>vs Green–Kelly</th>" in page
    assert "<td>oracle (whole library)</td>" in page and "green_kelly" not in page.split("<table>")[1]
