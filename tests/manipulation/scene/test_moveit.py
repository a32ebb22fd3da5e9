"""Scenes from MoveIt problem files (``domain.scenes: moveit_problems``), on problem files the
test writes for the shipped iiwa: the split, the shapes, bad input located at its key, and a
whole run from the command line."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from toolbox.domain import ConfigError
from toolbox.manipulation.scene.obstacles import Box, Cylinder, obstacles_to_sdf
from toolbox.manipulation.scene.moveit import problem_scene, shapes, split_problems
from toolbox.manipulation.scene.config import MoveItProblems

JOINTS = [f"iiwa_joint_{i}" for i in range(1, 8)]
START = [0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
SCENE = """\
name: problem
world:
  collision_objects:
    - id: shelf
      header: {{frame_id: {frame}}}
      primitives:
        - type: box
          dimensions: [0.3, 0.6, 0.04]
        - type: cylinder
          dimensions: [0.4, 0.03]
      primitive_poses:
        - position: [{x}, 0.0, 0.6]
          orientation: [0, 0, 0.3826834, 0.9238795]
        - position: [{x}, -0.35, 0.2]
          orientation: [0, 0, 0, 1]
"""


class _Kin:
    """What a scene needs of the robot's kinematics: the planned joints and the tool point."""

    joint_names = tuple(JOINTS)
    q_lower, q_upper = np.full(7, -3.0), np.full(7, 3.0)

    @staticmethod
    def tool_positions(q):
        return np.zeros((len(q), 3))


def _request(goal_yaw: float, joints=JOINTS) -> str:
    goal = [goal_yaw, 0.4, 0.0, -1.4, 0.0, 1.0, 0.0]
    lines = ["group_name: arm", "start_state:", "  joint_state:",
             f"    name: [{', '.join(joints)}]", f"    position: {START}",
             "goal_constraints:", "  - joint_constraints:"]
    for name, value in zip(joints, goal):
        lines += [f"      - joint_name: {name}", f"        position: {value}"]
    return "\n".join(lines) + "\n"


def write_problems(root: Path, families=("shelf", "table"), n=5, frame="world", joints=JOINTS) -> Path:
    for f, family in enumerate(families):
        folder = root / family
        folder.mkdir(parents=True)
        for i in range(1, n + 1):
            (folder / f"scene{i:04d}.yaml").write_text(SCENE.format(frame=frame, x=0.85 + 0.02 * i))
            (folder / f"request{i:04d}.yaml").write_text(_request(-0.6 + 0.25 * i + f, joints))
    return root


def test_split_is_per_family_balanced_and_deterministic(tmp_path):
    root = write_problems(tmp_path / "problems")
    source = MoveItProblems(problems=str(root), train_families=("shelf", "table"),
                            test_families=("shelf", "table"), train_fraction=0.6)
    split = split_problems(source)
    assert [len(split["train"]), len(split["test"])] == [6, 4]
    assert [p.family for p in split["train"][:4]] == ["shelf", "table", "shelf", "table"]
    names = {s: [p.name for p in split[s]] for s in split}
    assert not set(names["train"]) & set(names["test"])
    assert names == {s: [p.name for p in split_problems(source)[s]] for s in split}
    other = split_problems(source.model_copy(update={"split_seed": 5}))
    assert [p.name for p in other["train"]] != names["train"]
    holdout = split_problems(source.model_copy(update={"train_families": ("shelf",),
                                                       "test_families": ("table",)}))
    assert {p.family for p in holdout["train"]} == {"shelf"} and len(holdout["train"]) == 5
    assert {p.family for p in holdout["test"]} == {"table"} and len(holdout["test"]) == 5


def test_a_problem_becomes_a_scene_with_its_shapes_start_and_goal(tmp_path):
    root = write_problems(tmp_path / "problems")
    source = MoveItProblems(problems=str(root), train_families=("shelf",), test_families=("table",))
    scene = problem_scene(source, "test", 0, _Kin(), SimpleNamespace(model="model",
                                                                      base_link="iiwa_link_0"))
    box, cylinder = scene.boxes
    assert isinstance(box, Box) and isinstance(cylinder, Cylinder)
    assert box.size_m == pytest.approx((0.3, 0.6, 0.04))
    np.testing.assert_allclose(box.rotation()[:2, 0], [np.cos(np.pi / 4), np.sin(np.pi / 4)],
                               atol=1e-6)
    assert (cylinder.radius_m, cylinder.length_m) == pytest.approx((0.03, 0.4))
    np.testing.assert_allclose(scene.q_start, START)
    assert scene.target is None and scene.family == "table"
    assert "<cylinder>" in scene.to_sdf()


def _one_problem(tmp_path, goal_yaw: float):
    folder = tmp_path / "problems" / "table"
    folder.mkdir(parents=True)
    (folder / "scene0001.yaml").write_text(SCENE.format(frame="world", x=0.7))
    (folder / "request0001.yaml").write_text(_request(goal_yaw))
    from toolbox.datasets.moveit import read_problem
    from toolbox.manipulation.scene.moveit import scene_of_problem

    problem = read_problem(folder / "scene0001.yaml", folder / "request0001.yaml")
    return lambda: scene_of_problem(problem, "test", 0, _Kin(), SimpleNamespace(model="m", base_link=None), ("world",))


def test_a_goal_that_misses_a_limit_by_rounding_is_moved_onto_it_and_said_once(tmp_path, caplog, monkeypatch):
    from toolbox.manipulation.scene import moveit

    monkeypatch.setattr(moveit, "_SAID", [])
    build = _one_problem(tmp_path, 3.0 + 2.65e-6)  # the benchmark's Fetch: pi past 3.14159
    with caplog.at_level("WARNING", logger="toolbox"):
        scene, again = build(), build()
    assert scene.q_goal[0] == 3.0 and again.q_goal[0] == 3.0
    said = [r.getMessage() for r in caplog.records]
    assert len(said) == 1 and "request0001.yaml: the goal: 1 joint value(s) within 1e-05" in said[0]
    assert "iiwa_joint_1 = 3.00000265, limits [-3, 3]" in said[0]


def test_a_goal_beyond_a_limit_is_one_line_naming_the_file_joint_and_digits(tmp_path):
    build = _one_problem(tmp_path, 3.0004)
    with pytest.raises(ConfigError) as error:
        build()
    text = str(error.value)
    assert "request0001.yaml: the goal is outside the robot's joint limits: iiwa_joint_1 = 3.0004, " \
           "limits [-3, 3], 0.0004 outside (more than the 1e-05 of rounding that is reconciled)" in text
    assert error.value.loc == ("scenes",)


def test_a_problem_is_read_only_when_its_environment_is_built(tmp_path):
    root = write_problems(tmp_path / "problems")
    source = MoveItProblems(problems=str(root), train_families=("shelf",), test_families=("table",))
    broken = split_problems(source)["test"][1]
    Path(broken.scene_file).write_text("world: [unclosed\n")
    assert len(split_problems(source)["test"]) == 5  # listing the split reads no file
    kin, robot = _Kin(), SimpleNamespace(model="model", base_link="iiwa_link_0")
    assert problem_scene(source, "test", 0, kin, robot).family == "table"
    with pytest.raises(ValueError, match=re.escape(str(broken.scene_file))):
        problem_scene(source, "test", 1, kin, robot)


def test_the_evaluation_key_follows_a_problem_folder_by_content(tmp_path):
    import shutil

    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.manipulation.domain import ManipulationDomain

    def key(root):
        source = MoveItProblems(problems=str(root), train_families=("shelf",), test_families=("table",))
        return json.dumps(ManipulationDomain(ManipulationConfig(scenes=source), 1).evaluation_key(),
                          sort_keys=True)

    root = write_problems(tmp_path / "problems")
    first = key(root)
    shutil.copytree(root, tmp_path / "moved")
    assert key(tmp_path / "moved") == first and str(root) not in first
    scene = tmp_path / "moved" / "table" / "scene0001.yaml"
    scene.write_text(scene.read_text().replace("0.6]", "0.61]"))
    assert key(tmp_path / "moved") != first


def test_bad_problem_input_names_its_key(tmp_path):
    root = write_problems(tmp_path / "problems")
    with pytest.raises(ConfigError) as error:
        split_problems(MoveItProblems(problems=str(root), train_families=("shelf", "nope")))
    assert error.value.loc == ("scenes", "train_families") and "shelf, table" in str(error.value)
    other = write_problems(tmp_path / "other", joints=["a", "b", "c", "d", "e", "f", "g"])
    source = MoveItProblems(problems=str(other), train_families=("shelf",), test_families=("table",))
    with pytest.raises(ConfigError) as error:
        problem_scene(source, "train", 0, _Kin(), SimpleNamespace(model="m", base_link=None))
    assert error.value.loc == ("robot", "joints")
    framed = write_problems(tmp_path / "framed", frame="camera")
    problem = split_problems(MoveItProblems(problems=str(framed), train_families=("shelf",),
                                            test_families=("table",)))["train"][0].read()
    with pytest.raises(ConfigError) as error:
        shapes(problem, ("world",))
    assert error.value.loc == ("scenes", "world_frames")


def _scenario(path: Path, problems: Path, train: int) -> Path:
    path.write_text(f"""\
name: problems_run
random_seed: 3
train: {train}
test: 2
slots: 2
domain:
  kind: manipulation
  scenes: {{kind: moveit_problems, problems: {problems}, train_fraction: 0.5,
            train_families: [shelf, table], test_families: [shelf, table]}}
  seeds: {{n_left: 2, n_right: 2, n_direct: 2, n_waypoints: 12}}
  optimizer: {{kind: chomp, max_iterations: 10}}
  fallback: {{enabled: false}}
methods:
  - {{kind: static_greedy, name: static greedy}}
  - {{kind: conseqopt_regressor, name: ConSeqOpt regression}}
report: {{recordings: 1}}
""")
    return path


def test_a_run_on_problem_files_and_a_split_too_small(tmp_path):
    root = write_problems(tmp_path / "problems", n=3)
    good = _scenario(tmp_path / "run.yaml", root, train=4)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "toolbox.run", str(good), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    assert "static greedy" in json.dumps(results["methods"] if "methods" in results else results)
    assert (out / "index.html").is_file() and list((out / "recordings").glob("*.html"))
    # the saved model answers a query given as files, and records it
    scene, request = root / "table" / "scene0002.yaml", root / "table" / "request0002.yaml"
    plan = [sys.executable, "-m", "toolbox.plan", str(out / "model"), str(scene), str(request)]
    done = subprocess.run(plan + ["--meshcat", str(tmp_path / "q.html")], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode in (0, 1), done.stderr[-2000:]
    assert "listed" in done.stdout and (tmp_path / "q.html").stat().st_size > 100_000
    sdf = tmp_path / "shelf.sdf"  # the same query as one SDFormat scene file
    from toolbox.manipulation.scene.moveit import shapes
    from toolbox.datasets import read_problem
    sdf.write_text(obstacles_to_sdf(shapes(read_problem(scene, request), ("world",))))
    start = ",".join(str(v) for v in START)
    goal = ",".join(str(v) for v in read_problem(scene, request).goal_positions(JOINTS))
    done = subprocess.run(plan[:4] + [str(sdf), "--start", start, "--goal", goal],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode in (0, 1), done.stderr[-2000:]
    assert "listed" in done.stdout and "shelf.sdf" in done.stdout
    bare = subprocess.run(plan[:4] + [str(sdf), "--start", start, "--goal", goal, "--no-postprocess"],
                          capture_output=True, text=True, timeout=300)
    assert bare.returncode == done.returncode, bare.stderr[-2000:]
    (listed, _, answer), (listed_bare, _, answer_bare) = (out.stdout.splitlines()[:3] for out in (done, bare))
    assert listed_bare == listed and answer_bare.split(" (")[0] == answer.split(" (")[0]
    if "succeeded" in answer:  # the raw path before shortcuts is never faster
        cost = re.compile(r": cost ([0-9.e+-]+) s, duration [0-9.e+-]+ s$")
        assert float(cost.search(answer_bare)[1]) >= float(cost.search(answer)[1])
    done = subprocess.run(plan[:4] + [str(sdf)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "give both 'start' and 'goal'" in done.stderr
    blocked = tmp_path / "blocked.yaml"  # a box around the arm's base: the start collides
    blocked.write_text(SCENE.format(frame="world", x=0.0).replace("[0.3, 0.6, 0.04]", "[0.6, 0.6, 0.6]"))
    for files, extra, message in (
            ([scene, request], ["--start", "9,0,0,0,0,0,0"], "'start' parameter is outside the joint limits"),
            ([scene, request], ["--goal", "1,2"], "'goal' parameter must be 7 finite joint positions"),
            ([blocked, request], [], "'start' configuration is in collision")):
        failed = subprocess.run(plan[:4] + [str(f) for f in files] + extra, capture_output=True,
                                text=True, timeout=300)
        assert failed.returncode == 2 and message in failed.stderr, (extra, failed.stderr[-500:])
    bad = _scenario(tmp_path / "bad.yaml", root, train=5)
    failed = subprocess.run([sys.executable, "-m", "toolbox.run", str(bad), "--out",
                             str(tmp_path / "out2")], capture_output=True, text=True, timeout=120)
    assert failed.returncode == 2
    assert f"{bad}:3:" in failed.stderr and "train: must be <= 4" in failed.stderr
    assert not (tmp_path / "out2").exists()


def test_a_small_panda_run_on_motionbenchmaker(tmp_path):
    """The MotionBenchMaker Panda end to end (skipped where the dataset was never fetched)."""
    from toolbox.datasets import DatasetNotFound, dataset_path

    try:
        dataset_path("motionbenchmaker")
    except DatasetNotFound:
        pytest.skip("needs the MotionBenchMaker dataset: python -m toolbox.datasets fetch motionbenchmaker")
    scenario = tmp_path / "panda.yaml"
    scenario.write_text("""\
name: panda_small
random_seed: 1
train: 3
test: 2
slots: 2
domain:
  kind: manipulation
  robot:
    model: dataset://motionbenchmaker/panda/panda.urdf
    packages: {meshes: dataset://motionbenchmaker/panda/meshes}
    base_link: panda_link0
    tool_frame: null
    srdf: dataset://motionbenchmaker/panda/panda.srdf
    collision_spheres: dataset://motionbenchmaker/panda/panda_spherized.urdf
  scenes: {kind: moveit_problems, train_families: [table_pick], test_families: [table_pick]}
  seeds: {n_left: 0, n_right: 0, n_direct: 4, n_waypoints: 16}
  optimizer: {kind: chomp, max_iterations: 20}
  fallback: {enabled: false}
methods:
  - {kind: static_greedy, name: static greedy}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression}
report: {recordings: 0}
""")
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "toolbox.run", str(scenario), "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    assert results["action_ids"] == ["direct_00", "direct_01", "direct_02", "direct_03", "straight_line"]
    assert results["sizes"]["test"] == 2 and "static greedy" in results["methods"]
