"""ManipulationDomain against the pipeline's contract (toolbox.domain)."""

import json
import os
import pickle
import subprocess
import sys
import types

import numpy as np
import pytest

from toolbox.domain import Domain, Evaluation, Features
from toolbox.manipulation.judge.certify import certify
from toolbox.manipulation.judge.collision import execution_time_s, independent_check
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.domain import ManipulationDomain


@pytest.fixture(scope="module")
def domain():
    config = ManipulationConfig.model_validate_json(
        '{"seeds": {"n_left": 2, "n_right": 2, "n_waypoints": 24},'
        ' "obstacles": {"families": [{"kind": "clutter"}]}}')
    return ManipulationDomain(config, random_seed=3)


@pytest.fixture(scope="module")
def scene(domain):
    return domain.environment("train", 0, np.random.SeedSequence(4))


def test_domain_protocol(domain):
    assert isinstance(domain, Domain)
    assert domain.action_ids() == ["left_00", "left_01", "right_00", "right_01"]
    assert domain.reference_ids() == ["straight_line", "rrt_connect"]
    key = domain.evaluation_key()
    assert json.loads(json.dumps(key)) == key


def test_evaluate_returns_certified_post_processed_trajectories(domain, scene):
    ids = domain.reference_ids() + domain.action_ids()
    evaluations = domain.evaluate(scene, ids)
    assert len(evaluations) == len(ids)
    for action, ev in zip(ids, evaluations):
        assert isinstance(ev, Evaluation)
        traj = ev.arrays["trajectory"]
        assert traj.dtype == np.float32 and traj.shape[1] == 7
        np.testing.assert_allclose(traj[0], scene.q_start, atol=1e-6)
        np.testing.assert_allclose(traj[-1], scene.q_goal, atol=1e-6)
        assert ev.time_s > 0 and np.isfinite(ev.cost)
        assert {"toppra_s", "toppra_raw_s", "proxy_raw_s"} <= set(ev.arrays)
        if ev.success:
            assert "certified" in ev.status and "shortcuts" in ev.status
            assert ev.cost < domain.config.failure_penalty_s
            # the cost is the proxy of the post-processed path, never more than the raw one's
            assert ev.cost == pytest.approx(execution_time_s(traj.astype(float)), rel=1e-5)
            assert ev.cost <= ev.arrays["proxy_raw_s"][0] + 1e-6
            assert ev.arrays["toppra_s"][0] > 0 and ev.arrays["toppra_raw_s"][0] > 0
            # the stored trajectory passes a fresh certificate, and an independent check: a
            # freshly built plant and checker, zero padding, every 0.005 rad
            assert certify(domain.scene_model(scene), traj.astype(float)).success
            assert independent_check(scene.to_sdf(), traj, 0.005) is None, action
        else:
            assert ev.cost == domain.config.failure_penalty_s
            assert np.isnan(ev.arrays["toppra_s"][0])
    assert any(ev.success for ev in evaluations)
    # the same scene rebuilt from plain data in a fresh domain gives the same outcome
    fresh = ManipulationDomain(domain.config, random_seed=3)
    again = fresh.evaluate(scene, ids[:2])
    for a, b in zip(again, evaluations[:2]):
        assert (a.success, a.cost, a.status) == (b.success, b.cost, b.status)


def _busy_cores():
    """One busy-looping process per core, to load the machine."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"])
            for _ in range(os.cpu_count() or 2)]


def test_outcomes_do_not_depend_on_machine_load():
    """A small evaluation (library, straight line and RRTConnect) run twice, once on a
    machine loaded by a busy loop on every core: identical costs, successes and statuses."""
    config = ManipulationConfig.model_validate_json(
        '{"seeds": {"n_left": 2, "n_right": 2, "n_waypoints": 24}}')

    def run():
        domain = ManipulationDomain(config, random_seed=5)
        scenes = [domain.environment("test", i, np.random.SeedSequence(5, spawn_key=(1, i)))
                  for i in range(2)]
        ids = domain.reference_ids() + domain.action_ids()
        return [[(e.cost, e.success, e.status, repr(float(e.arrays["toppra_s"][0])))
                 for e in domain.evaluate(s, ids)] for s in scenes], [s.q_goal for s in scenes]

    quiet, goals = run()
    hogs = _busy_cores()
    try:
        loaded, loaded_goals = run()
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    np.testing.assert_array_equal(np.array(goals), np.array(loaded_goals))
    assert quiet == loaded
    assert any(ok for scene in quiet for _, ok, _, _ in scene)


def test_scene_is_plain_data(domain, scene):
    copy = pickle.loads(pickle.dumps(scene))
    assert copy.boxes == scene.boxes and copy.key == scene.key
    np.testing.assert_array_equal(copy.q_goal, scene.q_goal)
    assert json.loads(json.dumps(scene.as_dict()))["family"] == "clutter"


def test_features_shapes(domain, scene):
    features = domain.features(scene)
    assert isinstance(features, Features)
    assert features.F.shape == (4, 17)
    assert features.X.ndim == 1 and np.all(np.isfinite(features.X))


def test_unknown_action_is_an_error(domain, scene):
    with pytest.raises(ValueError, match="unknown action ids"):
        domain.evaluate(scene, ["left_99"])


def test_trajopt_failure_is_data_not_an_exception(scene):
    config = ManipulationConfig.model_validate_json(
        '{"seeds": {"n_left": 1, "n_right": 0, "n_waypoints": 16},'
        ' "optimizer": {"kind": "kinematic_trajopt", "max_iterations": 1}}')
    domain = ManipulationDomain(config, random_seed=3)
    (ev,) = domain.evaluate(scene, ["left_00"])
    assert ev.status.startswith("snopt ") and "safety net" not in ev.status
    assert ev.arrays["trajectory"].shape[1] == 7


def test_seeds_are_named_the_straight_line_and_the_library(domain, scene):
    seeds = domain.seeds(scene)
    assert seeds.straight.action_id == "straight_line" and seeds.straight.side == 0.0
    assert [s.action_id for s in seeds.library] == domain.action_ids()
    assert seeds.ids() == ["straight_line", *domain.action_ids()]
    assert seeds.by_id("right_01") is seeds.library[3]
    assert seeds.by_id("straight_line") is seeds.straight
    np.testing.assert_allclose(seeds.straight.waypoints[[0, -1]], [scene.q_start, scene.q_goal])
    with pytest.raises(ValueError, match="unknown seed id 'left_99'; choose from"):
        seeds.by_id("left_99")
    # the features read the library in action order and the straight line for the context
    features = domain.features(scene)
    assert features.F.shape[0] == len(seeds.library)


def test_a_query_evaluation_is_the_runs_judgement_of_the_scene_keyed_by_content(domain, scene):
    from toolbox.domain import QueryEvaluation

    from toolbox.manipulation.query import content_key
    from toolbox.manipulation.seeds.library import FALLBACK

    assert isinstance(domain, QueryEvaluation)
    ids = domain.reference_ids() + domain.action_ids()
    key, seeds = content_key(scene), domain.seeds(scene)
    run = [domain.evaluate_fallback(scene, query_key=key) if a == FALLBACK
           else domain.evaluate_seed(scene, seeds.by_id(a), query_key=key) for a in ids]
    # keyed by its content, a query is the run's judgement of that scene
    for action, ev in zip(ids, run):
        query = domain.evaluate_for_query(scene, action)
        assert (query.success, query.cost) == (ev.success, ev.cost), action
        np.testing.assert_array_equal(query.arrays["trajectory"], ev.arrays["trajectory"])
        np.testing.assert_array_equal(query.arrays["toppra_s"], ev.arrays["toppra_s"])
        assert np.isnan(query.arrays["toppra_raw_s"][0])  # a report measure: not timed
        assert "TOPPRA found no" not in query.status or "TOPPRA found no" in ev.status
        raw = domain.evaluate_for_query(scene, action, postprocess=False)
        assert raw.success == ev.success, action
        if raw.success:  # the certified optimizer output, before shortcuts: never faster
            assert "not post-processed" in raw.status and raw.cost >= ev.cost - 1e-9
            assert raw.arrays["proxy_raw_s"][0] == raw.cost
            assert certify(domain.certifier(scene), raw.arrays["trajectory"].astype(float)).success
    with pytest.raises(ValueError, match="unknown action id 'left_99'"):
        domain.evaluate_for_query(scene, "left_99")
    without = ManipulationDomain(domain.config.model_copy(
        update={"fallback": domain.config.fallback.model_copy(update={"enabled": False})}), 3)
    assert "rrt_connect" not in without.action_ids()  # a run does not evaluate it on every scene
    assert without.fallback_action() == "rrt_connect"  # a query still falls back on it
    fell_back = without.evaluate_for_query(scene, "rrt_connect")
    assert fell_back.status == domain.evaluate_for_query(scene, "rrt_connect").status


def test_phase_seconds_split_the_evaluations_time(domain, scene):
    before = dict(domain.phase_seconds)
    evaluations = domain.evaluate(scene, domain.action_ids())
    spent = {k: domain.phase_seconds[k] - before[k] for k in before}
    assert spent["plan"] == 0.0  # no fallback asked for
    assert spent["optimize"] > 0.0 and spent["certify"] > 0.0
    assert (spent["postprocess"] > 0.0) == any(e.success for e in evaluations)
    assert sum(spent.values()) <= sum(e.time_s for e in evaluations)


def test_a_change_of_the_measures_recomputes_stored_evaluations_but_keeps_saved_models(monkeypatch):
    from toolbox.evaluation import environments_key, evaluation_key
    from toolbox.manipulation import domain as domain_module
    scenario = types.SimpleNamespace(random_seed=3)  # the keys read only its seed
    built = ManipulationDomain(ManipulationConfig(), 3)
    before = evaluation_key(scenario, built), environments_key(scenario, built)
    monkeypatch.setattr(domain_module, "MEASURES_VERSION", domain_module.MEASURES_VERSION + 1)
    assert evaluation_key(scenario, built) != before[0]
    assert environments_key(scenario, built) == before[1]
    monkeypatch.setattr(domain_module, "DOMAIN_VERSION", domain_module.DOMAIN_VERSION + 1)
    assert environments_key(scenario, built) != before[1]
