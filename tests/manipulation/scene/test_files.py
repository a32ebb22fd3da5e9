"""Scenes from scene files (``domain.scenes: {kind: scene_files}``): SDFormat and model
directives give the obstacles the test wrote, starts and goals come from the list or the
entry, bad input stops with one located line (exit 2, nothing written), and a small run."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from toolbox import pipeline
from toolbox.manipulation.scene.fixed import rpy_to_quaternion
from toolbox.manipulation.scene.geometry import scene_file_obstacles
from toolbox.manipulation.scene.shapes import Box, Cylinder, Sphere
from toolbox.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[3]
START = [-0.915, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
GOAL = [0.026, 0.666, -0.017, -1.495, 0.008, 0.931, 0.0]
OTHER_START = [0.986, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
OTHER_GOAL = [0.0, 0.992, 0.0, -0.89, 0.0, 1.21, 0.0]

SDF = """<?xml version="1.0"?>
<sdf version="1.9"><model name="room"><static>true</static>
  <link name="things"><pose>0.1 0 0 0 0 0</pose>
    <collision name="table"><pose>0.62 0 -0.025 0 0 0</pose><geometry><box><size>0.9 1.4 0.05</size></box></geometry></collision>
    <collision name="post"><pose>0.9 0.5 0.3 0.3 0 0</pose><geometry><cylinder><radius>0.03</radius><length>0.6</length></cylinder></geometry></collision>
    <collision name="ball"><pose>0.9 -0.5 0.3 0 0 0</pose><geometry><sphere><radius>0.05</radius></sphere></geometry></collision>
    {extra}
  </link></model></sdf>
"""
PART = """<?xml version="1.0"?>
<sdf version="1.9"><model name="wall"><link name="wall">
  <collision name="wall"><geometry><box><size>0.6 0.04 0.9</size></box></geometry></collision>
</link></model></sdf>
"""
DMD = """directives:
- add_model: {name: wall, file: package://parts/wall.sdf}
- add_weld:
    parent: world
    child: wall::wall
    X_PC: {translation: [0.5, 0.7, 0.45], rotation: !Rpy { deg: [0.0, 0.0, 30.0] }}
"""


@pytest.fixture()
def files(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "wall.sdf").write_text(PART)
    (tmp_path / "room.sdf").write_text(SDF.format(extra=""))
    (tmp_path / "wall.dmd.yaml").write_text(DMD)
    return tmp_path


def test_an_sdformat_file_gives_the_shapes_it_holds(files):
    table, post, ball = scene_file_obstacles(str(files / "room.sdf"))
    assert isinstance(table, Box) and isinstance(post, Cylinder) and isinstance(ball, Sphere)
    assert table.name == "table_0" and post.name == "post_1" and ball.name == "ball_2"
    np.testing.assert_allclose(table.center_m, (0.72, 0.0, -0.025), atol=1e-12)
    np.testing.assert_allclose(table.size_m, (0.9, 1.4, 0.05))
    np.testing.assert_allclose(table.rotation(), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(post.center_m, (1.0, 0.5, 0.3), atol=1e-12)
    assert (post.radius_m, post.length_m) == pytest.approx((0.03, 0.6))
    np.testing.assert_allclose(post.rotation(),
                               Cylinder("p", (0, 0, 0), 1, 1, rpy_to_quaternion(0.3, 0, 0)).rotation(),
                               atol=1e-12)
    np.testing.assert_allclose(ball.center_m, (1.0, -0.5, 0.3), atol=1e-12)
    assert ball.radius_m == pytest.approx(0.05)


def test_a_model_directive_file_places_its_models(files):
    (wall,) = scene_file_obstacles(str(files / "wall.dmd.yaml"), (("parts", str(files / "parts")),))
    expected = Box("wall", (0.5, 0.7, 0.45), (0.6, 0.04, 0.9), math.radians(30.0))
    np.testing.assert_allclose(wall.center_m, expected.center_m, atol=1e-12)
    np.testing.assert_allclose(wall.size_m, expected.size_m)
    np.testing.assert_allclose(wall.rotation(), expected.rotation(), atol=1e-12)


SCENARIO = """\
name: files
random_seed: 1
train: {train}
test: 1
slots: 2
domain:
  kind: manipulation
  scenes:
    kind: scene_files
    packages: {{parts: parts}}
    start_rad: {start}
    goal_rad: {goal}
    train:
      - room.sdf
      - {{file: wall.dmd.yaml, start_rad: {other_start}, goal_rad: {other_goal}}}
    test: [{test}]
  seeds: {{n_left: 1, n_right: 1, n_direct: 1, n_waypoints: 12}}
  optimizer: {{kind: chomp, max_iterations: 10}}
  fallback: {{enabled: false}}
methods:
  - {{kind: static_greedy, name: static greedy}}
report: {{recordings: 0}}
"""


def _write(folder: Path, **values) -> Path:
    fields = {"train": 2, "start": START, "goal": GOAL, "other_start": OTHER_START,
              "other_goal": OTHER_GOAL, "test": "room.sdf", **values}
    path = folder / "files.yaml"
    path.write_text(SCENARIO.format(**fields))
    return path


def test_starts_and_goals_come_from_the_list_or_the_entry(files):
    scenario = load_scenario(_write(files))
    domain = pipeline.prepare(scenario)
    first, second = (domain.environment("train", i, None) for i in range(2))
    np.testing.assert_array_equal(first.q_start, START)
    np.testing.assert_array_equal(first.q_goal, GOAL)
    np.testing.assert_array_equal(second.q_start, OTHER_START)
    np.testing.assert_array_equal(second.q_goal, OTHER_GOAL)
    assert (first.family, second.family) == ("room", "wall") and first.target is None
    assert [b.name for b in second.boxes] == ["wall_0"]


MESH = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
BAD_LOAD = [
    ("missing_file", {"test": "nowhere.sdf"}, "domain.scenes.test.0: file not found: "),
    ("not_a_scene_file", {"test": "parts"}, "domain.scenes.test.0: not a regular file"),
    ("wrong_suffix", {"test": "files.yaml"}, "domain.scenes.test.0: "),
]
BAD_PREPARE = [
    ("unparsable", {"test": "broken.sdf"}, "domain.scenes.test.0: ", "broken.sdf: Drake cannot parse it: "),
    ("capsule", {"test": "capsule.sdf"}, "domain.scenes.test.0: ",
     "geometry 'room::pill' is a Capsule; obstacles must be boxes, cylinders, spheres or meshes"),
    ("flat_mesh", {"test": "bad_mesh.sdf"}, "domain.scenes.test.0: ", "vertices_m span no volume"),
    ("short_start", {"start": START[:6]}, "domain.scenes.start_rad: ",
     "has 6 values; the robot plans 7 joints"),
    ("start_outside_limits", {"other_start": [3.5] + OTHER_START[1:]}, "domain.scenes.train.1.start_rad: ",
     "is outside the joint limits in wall.dmd.yaml (train 1): iiwa_joint_1 = 3.5"),
    ("goal_in_collision", {"test": "block.sdf"}, "domain.scenes.goal_rad: ",
     "is in collision in block.sdf (test 0): "),
    ("too_few_files", {"train": 3}, "train: ", "must be <= 2: the domain's train split has 2 environments"),
]


def _bad_files(folder: Path) -> None:
    (folder / "broken.sdf").write_text("<sdf version='1.9'><model name='x'><link name='a'>")
    (folder / "tet.obj").write_text(MESH)
    (folder / "mesh.sdf").write_text(SDF.format(
        extra="<collision name='tet'><geometry><mesh><uri>tet.obj</uri></mesh></geometry></collision>"))
    (folder / "capsule.sdf").write_text(SDF.format(
        extra="<collision name='pill'><geometry><capsule><radius>0.02</radius><length>0.1</length></capsule></geometry></collision>"))
    (folder / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "bad_mesh.sdf").write_text(SDF.format(
        extra="<collision name='flat'><geometry><mesh><uri>flat.obj</uri></mesh></geometry></collision>"))
    (folder / "block.sdf").write_text(SDF.format(
        extra="<collision name='block'><pose>0.5 0 0.3 0 0 0</pose><geometry><box><size>0.2 0.2 0.2</size></box></geometry></collision>"))


@pytest.mark.parametrize("values, message", [b[1:] for b in BAD_LOAD], ids=[b[0] for b in BAD_LOAD])
def test_bad_scene_file_entries_stop_the_load(files, values, message):
    path = _write(files, **values)
    with pytest.raises(ScenarioError, match=re.escape(message)) as error:
        load_scenario(path)
    assert str(error.value).startswith(f"{path}:") and len(str(error.value).splitlines()) == 1


@pytest.mark.parametrize("values, key, message", [b[1:] for b in BAD_PREPARE],
                         ids=[b[0] for b in BAD_PREPARE])
def test_bad_scene_files_stop_at_prepare_with_one_located_line(files, values, key, message):
    _bad_files(files)
    path = _write(files, **values)
    with pytest.raises(ScenarioError, match=re.escape(message)) as error:
        pipeline.prepare(load_scenario(path))
    text = str(error.value)
    assert len(text.splitlines()) == 1 and re.match(rf"{re.escape(str(path))}:\d+:\d+: {re.escape(key)}", text), text


def test_the_command_line_exits_2_and_writes_nothing(files):
    _bad_files(files)
    path, out = _write(files, test="capsule.sdf"), files / "out"
    done = subprocess.run([sys.executable, "-m", "toolbox.run", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr[-1000:]
    assert f"{path}:" in done.stderr and "is a Capsule" in done.stderr and not out.exists()


def test_a_mesh_in_a_scene_file_is_its_convex_hull_for_chomp_and_the_checker(files):
    """The mesh's hull (Drake's) is the obstacle: inside points have Drake's signed distance,
    outside ones at most it; the exported scene gives the checker the same polytope."""

    from toolbox.manipulation.scene.geometry import scene_file_obstacles
    from toolbox.manipulation.scene.obstacles import Convex, ObstacleSet, obstacles_to_sdf, signed_distance
    from toolbox.manipulation.robot.plant import scene_shapes

    _bad_files(files)
    *_, tet = scene_file_obstacles(str(files / "mesh.sdf"))
    assert isinstance(tet, Convex) and len(tet.vertices_m) == 4
    np.testing.assert_allclose(tet.center_m, (0.1, 0.0, 0.0))
    rng = np.random.default_rng(2)
    points = np.array(tet.center_m) + rng.uniform(-0.02, 0.12, (400, 3))
    ours = signed_distance(points, ObstacleSet.from_obstacles([tet]))[0][:, 0]
    from pydrake.planning import RobotDiagramBuilder
    builder = RobotDiagramBuilder(time_step=0.0)
    builder.parser().AddModelsFromString(obstacles_to_sdf([tet]), "sdf")
    builder.plant().Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sg = diagram.scene_graph()
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(context))
    theirs = np.array([query.ComputeSignedDistanceToPoint(p, 10.0)[0].distance for p in points])
    inside = theirs < 0
    assert inside.sum() > 10 and (~inside).sum() > 10
    np.testing.assert_allclose(ours[inside], theirs[inside], atol=1e-9)
    assert np.all(ours[~inside] <= theirs[~inside] + 1e-9)
    assert [type(s).__name__ for s, _ in scene_shapes(obstacles_to_sdf([tet]))] == ["Convex"]


def test_a_small_run_on_the_scene_files_example(tmp_path):
    scenario = load_scenario(ROOT / "scenarios" / "scene_files_quick.yaml")
    domain = scenario.domain
    small = domain.model_copy(update={
        "seeds": domain.seeds.model_copy(update={"n_left": 1, "n_right": 1, "n_direct": 1,
                                                 "n_waypoints": 12}),
        "optimizer": domain.optimizer.model_copy(update={"max_iterations": 10})})
    scenario = scenario.model_copy(update={
        "train": 2, "test": 1, "slots": 2, "domain": small,
        "report": scenario.report.model_copy(update={"recordings": 0})})
    results = pipeline.run(scenario, tmp_path / "out", workers=1)
    assert results["library"]["test"]["environments"] == 1
    assert (tmp_path / "out" / "scenes" / "test_000.sdf").read_text().count("<collision") == 2


def test_the_evaluation_key_follows_the_scenes_content_not_their_place(files, tmp_path_factory):
    from toolbox.manipulation.scene.geometry import scene_file_obstacles
    from toolbox.registry import build_domain

    def key(folder):
        scenario = load_scenario(_write(folder))
        return json.dumps(build_domain(scenario.domain, 1).evaluation_key(), sort_keys=True)

    first = key(files)
    moved = tmp_path_factory.mktemp("moved")
    shutil.copytree(files, moved, dirs_exist_ok=True)
    assert key(moved) == first and str(files) not in first
    (moved / "parts" / "wall.sdf").write_text(PART.replace("0.6 0.04 0.9", "0.6 0.04 0.8"))
    scene_file_obstacles.cache_clear()  # a part the directive file includes was edited
    assert key(moved) != first
