"""The planner a user adopts: ``plan()`` returns the path the final certificate proved, timed
along that very path; first and best modes; the random streams follow the scene's content;
the fallback answers inside ``plan()``; the command line writes the answer and says what it did.

One small run on MoveIt problem files written here for the shipped iiwa (CHOMP with a single
iteration, so that a scene with a box on the seeds' way defeats every seed and only the
RRTConnect fallback gets through)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolbox
from tests.manipulation.judge.test_timing import _on_path
from tests.manipulation.scene.test_moveit import _scenario, write_problems
from toolbox import pipeline
from toolbox.manipulation.judge.certify import certify
from toolbox.manipulation.query import content_key
from toolbox.manipulation.scene.moveit import split_problems
from toolbox.scenario import load_scenario

BLOCKER = """\
    - id: blocker
      header: {{frame_id: world}}
      primitives:
        - type: box
          dimensions: [0.2, 0.2, 0.2]
      primitive_poses:
        - position: [{x}, {y}, {z}]
          orientation: [0, 0, 0, 1]
"""


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("planner")
    scenario = _scenario(tmp / "run.yaml", write_problems(tmp / "problems", n=3), train=4)
    text = scenario.read_text()
    for old, new in (("max_iterations: 10", "max_iterations: 1"),
                     ("fallback: {enabled: false}", "fallback: {enabled: true, max_queries: 1500}"),
                     ("recordings: 1", "recordings: 0")):
        assert old in text
        text = text.replace(old, new)
    scenario.write_text(text)
    pipeline.run(load_scenario(scenario), tmp / "out", workers=1)
    return tmp, tmp / "out" / "model"


@pytest.fixture(scope="module")
def planner(bundle):
    return toolbox.load(bundle[1])


def _files(planner, split, index):
    problem = split_problems(planner.domain.config.scenes)[split][index]
    return [str(problem.scene_file), str(problem.request_file)]


@pytest.fixture(scope="module")
def blocked(bundle, planner):
    """A table problem with a box where the tool passes halfway along the straight line."""
    tmp, _ = bundle
    scene_file, request_file = _files(planner, "test", 1)
    free = planner.domain.query_environment([scene_file, request_file])
    x, y, z = planner.domain.tool_path((0.5 * (free.q_start + free.q_goal))[None])[0]
    path = tmp / "blocked.yaml"
    path.write_text(Path(scene_file).read_text() + BLOCKER.format(x=x, y=y, z=z))
    return [str(path), request_file]


def _assert_certified_and_timed(planner, environment, result):
    path = result.path
    assert path.dtype == np.float64 and path.ndim == 2 and len(path) >= 2
    np.testing.assert_array_equal(path.astype(np.float32), result.evaluation.arrays["trajectory"])
    assert np.array_equal(path[0], environment.q_start) and np.array_equal(path[-1], environment.q_goal)
    assert certify(planner.domain.certifier(environment), path).success
    times, positions, velocities = result.times_s, result.positions, result.velocities
    assert times[0] == 0.0 and np.all(np.diff(times) > 0) and result.duration_s == times[-1] > 0
    assert positions.shape == velocities.shape == (len(times), path.shape[1])
    assert np.array_equal(positions[0], path[0]) and np.array_equal(positions[-1], path[-1])
    assert not velocities[0].any() and not velocities[-1].any()
    assert _on_path(positions, path) <= 1e-9
    kin = planner.domain._kin
    assert np.all(positions >= kin.q_lower) and np.all(positions <= kin.q_upper)
    v_max, _ = planner.domain.joint_limits_rate(environment)
    assert np.all(np.abs(velocities) <= v_max * (1 + 1e-9))
    # every vertex is a sample: the samples' own polyline is the certified one
    for vertex in path:
        assert np.abs(positions - vertex).max(axis=1).min() == 0.0
    # the Drake trajectory is the same motion, and densely sampled it stays on the path
    trajectory = planner.domain.drake_trajectory(environment, path)
    assert trajectory.end_time() == pytest.approx(result.duration_s, abs=1e-12)
    dense = np.linspace(0.0, trajectory.end_time(), 3001)
    on_path = np.array([trajectory.value(t).ravel() for t in dense])
    assert _on_path(on_path, path) <= 1e-9
    np.testing.assert_allclose(np.array([trajectory.value(t).ravel() for t in times]), positions,
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array([trajectory.EvalDerivative(t, 1).ravel() for t in times[1:-1]]),
                               velocities[1:-1], rtol=0, atol=1e-6)


def test_plan_returns_the_certified_path_timed_along_it(planner):
    environment = planner.environment("test", 1)
    result = planner.plan(environment)
    assert result.success and not result.fallback and result.mode == "first"
    _assert_certified_and_timed(planner, environment, result)
    assert result.trajectory is result.path


def test_first_stops_at_the_first_success_and_best_keeps_the_cheapest(planner):
    differ = 0
    for split, index in (("train", 0), ("train", 1), ("train", 3), ("test", 1)):
        environment = planner.environment(split, index)
        truth = {a: planner.domain.evaluate_for_query(environment, a)
                 for a in planner.select(environment)}
        first, best = planner.plan(environment), planner.plan(environment, mode="best")
        wins = [a for a, e in truth.items() if e.success]
        assert wins, (split, index)
        assert first.actions == best.actions == list(truth)
        assert first.tried == first.actions[: first.actions.index(wins[0]) + 1]
        assert first.action == wins[0] and first.costs == [truth[a].cost for a in first.tried]
        assert best.mode == "best" and best.tried == best.actions
        assert best.costs == [truth[a].cost for a in best.tried]
        assert best.succeeded == [truth[a].success for a in best.tried]
        assert best.action == min(wins, key=lambda a: truth[a].cost)
        np.testing.assert_array_equal(best.path, truth[best.action].arrays["path"])
        differ += first.action != best.action
    assert differ  # these scenes include one whose cheapest success is not the first


def test_the_same_scene_gives_the_same_path_from_files_and_by_index(planner):
    for split, index in (("train", 1), ("test", 1)):
        by_index = planner.environment(split, index)
        from_files = planner.domain.query_environment(_files(planner, split, index))
        assert (by_index.key, from_files.key) == (f"{split}/{index}", "query/0")
        assert content_key(by_index) == content_key(from_files)
        a, b = planner.plan(by_index, mode="best"), planner.plan(from_files, mode="best")
        assert a.action == b.action and a.costs == b.costs
        assert np.array_equal(a.path, b.path) and np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.times_s, b.times_s)


def test_the_content_key_reads_numbers_not_names(planner):
    scene = planner.environment("test", 1)
    import dataclasses

    renamed = dataclasses.replace(scene, boxes=tuple(dataclasses.replace(b, name=f"x{i}")
                                                     for i, b in enumerate(scene.boxes)))
    moved_goal = dataclasses.replace(scene, q_goal=scene.q_goal + 1e-12)
    assert content_key(renamed) == content_key(scene) != content_key(moved_goal)


def test_when_every_listed_seed_fails_the_fallback_answers_inside_plan(planner, blocked):
    environment = planner.domain.query_environment(blocked)
    alone = planner.plan(environment, fallback=False)
    assert not alone.success and alone.tried == alone.actions and alone.path is None
    assert alone.times_s is None and alone.succeeded == [False] * len(alone.actions)
    for mode in ("first", "best"):
        result = planner.plan(environment, mode=mode)
        assert result.success and result.fallback and result.action == "rrt_connect"
        assert result.tried == result.actions + ["rrt_connect"]
        assert result.succeeded == [False] * len(result.actions) + [True]
        assert result.costs[:-1] == alone.costs
        _assert_certified_and_timed(planner, environment, result)


def test_plan_refuses_an_unknown_mode_and_a_fallback_that_is_not_a_bool(planner):
    environment = planner.environment("test", 1)
    with pytest.raises(ValueError, match=re.escape("The 'mode' parameter must be one of ['first', "
                                                   "'best']. Got 'fast' instead.")):
        planner.plan(environment, mode="fast")
    with pytest.raises(ValueError, match=re.escape("The 'fallback' parameter must be a bool. Got 1 instead.")):
        planner.plan(environment, fallback=1)


def _plan(model, *args):
    return subprocess.run([sys.executable, "-m", "toolbox.plan", str(model), *map(str, args)],
                          capture_output=True, text=True, timeout=600)


def test_the_command_writes_the_answer_and_says_its_units(bundle, planner, blocked, tmp_path):
    _, model = bundle
    out = tmp_path / "traj.npz"
    done = _plan(model, *blocked, "--mode", "best", "--out", out)
    assert done.returncode == 0, done.stderr[-2000:]
    expected = planner.plan(planner.domain.query_environment(blocked), mode="best")
    with np.load(out, allow_pickle=False) as answer:
        assert sorted(answer.files) == ["action", "path", "positions", "times_s", "velocities"]
        assert str(answer["action"]) == "rrt_connect"
        for name in ("times_s", "positions", "velocities", "path"):
            np.testing.assert_array_equal(answer[name], getattr(expected, name))
    lines = done.stdout.splitlines()
    assert lines[1] == "tried " + ", ".join(
        f"{a} (cost {c:.4g} s" + (")" if ok else ", failed)")
        for a, c, ok in zip(expected.tried, expected.costs, expected.succeeded))
    assert lines[2] == (f"rrt_connect succeeded (the fallback): cost {expected.evaluation.cost:.4g} s, "
                        f"duration {expected.duration_s:.3g} s")
    assert lines[3] == f"wrote {out}"


def test_the_command_exit_statuses(bundle, blocked, tmp_path):
    _, model = bundle
    out = tmp_path / "traj.npz"
    none = _plan(model, *blocked, "--no-fallback", "--out", out)
    assert none.returncode == 1, none.stderr[-2000:]
    assert "none succeeded" in none.stdout and not out.exists()
    nowhere = tmp_path / "missing" / "traj.npz"
    bad = _plan(model, "--out", nowhere)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr == f"--out: {nowhere}: the folder {nowhere.parent} does not exist\n"
    wrong = _plan(model, "--out", tmp_path / "traj.txt")
    assert wrong.returncode == 2 and "the answer is written as .npz" in wrong.stderr
    assert not list(tmp_path.iterdir())
    mode = _plan(model, "--mode", "fast")
    assert mode.returncode == 2 and "invalid choice: 'fast'" in mode.stderr
    helped = _plan(model, "--help")
    assert helped.returncode == 0
    assert "exit status:\n  0  an action (or the fallback) succeeded\n  1  none succeeded\n" \
           "  2  bad input" in helped.stdout and "--out traj.npz" in helped.stdout
