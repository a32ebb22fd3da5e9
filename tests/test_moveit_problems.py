"""Reading MoveIt / MotionBenchMaker problems: known answers on small files written here,
every kind of bad input as one located line, and (when the cache has it) all 700 Panda problems."""

import math
import re
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from toolbox.datasets import DatasetNotFound, MoveItProblem, ProblemError, dataset_path, read_family, read_problem
from toolbox.scenario import ScenarioError

S45 = math.sqrt(0.5)
SCENE = f"""\
name: ""
robot_model_name: panda
world:
  collision_objects:
    - id: shelf
      header:
        frame_id: world
      primitives:
        - type: box
          dimensions: [0.5, 0.25, 0.125]
        - type: cylinder
          dimensions: [0.2, 0.05]
      primitive_poses:
        - position: [1, 2, 3]
          orientation: [0, 0, {S45}, {S45}]
        - position: {{x: 0, y: 0, z: 1}}
          orientation: {{x: 0, y: 0, z: 0, w: 2}}
    - id: can
      pose:
        position: [1, 0, 0]
        orientation: [0, 0, {S45}, {S45}]
      primitives:
        - type: 2
          dimensions: [0.1]
      primitive_poses:
        - position: [0.5, 0, 0.25]
          orientation: [{S45}, 0, 0, {S45}]
"""
REQUEST = """\
group_name: panda_arm
start_state:
  joint_state:
    name: [j1, j2, finger]
    position: [0.1, -0.2, 0.04]
goal_constraints:
  - joint_constraints:
      - joint_name: j2
        position: 1.5
      - position: -1
        joint_name: j1
"""


def _problem(tmp_path, scene=SCENE, request=REQUEST, folder="box", number="0007"):
    (tmp_path / folder).mkdir(exist_ok=True)
    scene_path, request_path = tmp_path / folder / f"scene{number}.yaml", tmp_path / folder / f"request{number}.yaml"
    scene_path.write_text(scene)
    request_path.write_text(request)
    return scene_path, request_path


def test_obstacles_one_per_primitive_with_moveit_dimensions_and_quaternion_order(tmp_path):
    problem = read_problem(*_problem(tmp_path))
    assert (problem.name, problem.family, problem.index, problem.group) == ("box_0007", "box", 7, "panda_arm")
    box, cylinder, sphere = problem.obstacles
    assert (box.kind, box.size, box.height, box.radius) == ("box", (0.5, 0.25, 0.125), None, None)
    assert (cylinder.kind, cylinder.height, cylinder.radius, cylinder.size) == ("cylinder", 0.2, 0.05, None)
    assert (sphere.kind, sphere.radius) == ("sphere", 0.1)  # type code 2 of shape_msgs/SolidPrimitive
    assert [(o.object_id, o.frame_id) for o in problem.obstacles] == [("shelf", "world"), ("shelf", "world"), ("can", "")]
    # [x, y, z, w] in the file and in quaternion_xyzw: a quarter turn about z maps x onto y
    assert box.position == (1, 2, 3) and box.quaternion_xyzw == pytest.approx((0, 0, S45, S45))
    assert box.quaternion_wxyz == pytest.approx((S45, 0, 0, S45))
    assert box.transform()[:3, :3] @ [1, 0, 0] == pytest.approx([0, 1, 0])
    assert cylinder.quaternion_xyzw == (0, 0, 0, 1)  # normalized from w: 2


def test_pose_composes_with_primitive_poses(tmp_path):
    """Newer MoveIt: primitive_poses are relative to the object's pose (world = pose ∘ primitive_pose)."""
    sphere = read_problem(*_problem(tmp_path)).obstacles[2]
    X_WO = np.eye(4)
    X_WO[:3, :3], X_WO[:3, 3] = Rotation.from_quat([0, 0, S45, S45]).as_matrix(), [1, 0, 0]
    X_OP = np.eye(4)
    X_OP[:3, :3], X_OP[:3, 3] = Rotation.from_quat([S45, 0, 0, S45]).as_matrix(), [0.5, 0, 0.25]
    assert sphere.transform() == pytest.approx(X_WO @ X_OP)
    assert sphere.position == pytest.approx((1, 0.5, 0.25))
    expected = (Rotation.from_quat([0, 0, S45, S45]) * Rotation.from_quat([S45, 0, 0, S45])).as_quat()
    assert np.abs(np.dot(sphere.quaternion_xyzw, expected)) == pytest.approx(1)  # scipy is [x, y, z, w] too


def test_start_has_every_joint_and_goal_the_constrained_ones_in_file_order(tmp_path):
    problem = read_problem(*_problem(tmp_path))
    assert problem.start == {"j1": 0.1, "j2": -0.2, "finger": 0.04}
    assert problem.goal == {"j2": 1.5, "j1": -1.0} and problem.joint_names == ("j2", "j1")
    assert problem.start_positions().tolist() == [-0.2, 0.1]
    assert problem.goal_positions(["j1", "j2"]).tolist() == [-1.0, 1.5]
    with pytest.raises(ValueError, match="the goal has no joint 'finger'"):
        problem.goal_positions(["j1", "finger"])


def test_read_family_pairs_scenes_and_requests_by_number(tmp_path):
    for number in ("0010", "0002", "0001"):
        _problem(tmp_path, number=number)
    problems = read_family(tmp_path / "box")
    assert [p.index for p in problems] == [1, 2, 10] and {p.family for p in problems} == {"box"}
    assert all(isinstance(p, MoveItProblem) for p in problems)
    (tmp_path / "box" / "request0002.yaml").unlink()
    with pytest.raises(ProblemError, match=re.escape(f"{tmp_path / 'box' / 'request0002.yaml'}:1:1: "
                                                     "problem file not found (scene0002.yaml has no request)")):
        read_family(tmp_path / "box")
    with pytest.raises(ProblemError, match="no sceneNNNN.yaml files"):
        read_family(tmp_path)


def _replace(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


SHELF = "    - id: shelf\n"
BAD_SCENES = {
    "missing_key": (_replace(SCENE, "          dimensions: [0.5, 0.25, 0.125]\n", ""),
                    r"9:11: world\.collision_objects\.0\.primitives\.0\.dimensions: required key is missing"),
    "wrong_type": (_replace(SCENE, "[0.5, 0.25, 0.125]", "big"),
                   r"10:23: world\.collision_objects\.0\.primitives\.0\.dimensions: expected a list; found 'big'"),
    "not_a_number": (_replace(SCENE, "[0.5, 0.25, 0.125]", "[0.5, yes, 0.125]"),
                     r"10:29: world\.collision_objects\.0\.primitives\.0\.dimensions\.1: expected a number; found True"),
    "infinite": (_replace(SCENE, "[0.2, 0.05]", "[.inf, 0.05]"), r"\.primitives\.1\.dimensions\.0: must be a finite number"),
    "negative": (_replace(SCENE, "[0.2, 0.05]", "[0.2, -0.05]"), r"\.primitives\.1\.dimensions\.1: must be positive"),
    "dimension_count": (_replace(SCENE, "[0.2, 0.05]", "[0.2, 0.05, 1]"),
                        r"\.primitives\.1\.dimensions: a cylinder has 2 dimensions \(\[height, radius\]\); found 3"),
    "cone": (_replace(SCENE, "type: cylinder", "type: cone"), r"11:17: world\.collision_objects\.0\.primitives\.1\.type: "
             r"unsupported shape 'cone' \(supported: box, cylinder, sphere\)"),
    "mesh": (_replace(SCENE, SHELF, SHELF + "      meshes:\n        - vertices: [[0, 0, 0]]\n"),
             r"7:9: world\.collision_objects\.0\.meshes: unsupported shape: meshes"),
    "pose_count": (_replace(SCENE, "        - position: {x: 0, y: 0, z: 1}\n          orientation: {x: 0, y: 0, z: 0, w: 2}\n", ""),
                   r"world\.collision_objects\.0\.primitive_poses: 1 poses for 2 primitives"),
    "zero_quaternion": (_replace(SCENE, "w: 2", "w: 0"), r"\.primitive_poses\.1\.orientation: a zero quaternion"),
    "short_orientation": (_replace(SCENE, f"orientation: [0, 0, {S45}, {S45}]", "orientation: [0, 0, 1]"),
                          r"\.primitive_poses\.0\.orientation: expected 4 numbers \[x, y, z, w\]; found 3"),
    "remove": (_replace(SCENE, SHELF, SHELF + "      operation: 1\n"), r"\.0\.operation: operation 1 is not supported: only ADD"),
    "no_world": ("name: x\n", r"1:1: world: required key is missing"),
    "no_id": (_replace(SCENE, SHELF, "    - ids: shelf\n"), r"world\.collision_objects\.0\.id: required key is missing"),
    "yaml_syntax": (_replace(SCENE, "dimensions: [0.5, 0.25, 0.125]", "dimensions: [0.5, 0.25"), r"YAML syntax error"),
    "duplicate_key": (_replace(SCENE, SHELF, SHELF + "      id: again\n"), r"duplicate key 'id'"),
    "empty": ("", r"1:1: <top level>: the top level must be a mapping; found nothing \(an empty file\)"),
}
BAD_REQUESTS = {
    "length": (_replace(REQUEST, "[0.1, -0.2, 0.04]", "[0.1, -0.2]"),
               r"5:15: start_state\.joint_state\.position: 2 positions for 3 joint names"),
    "unknown_goal_joint": (_replace(REQUEST, "joint_name: j1", "joint_name: j9"),
                           r"11:21: goal_constraints\.0\.joint_constraints\.1\.joint_name: 'j9' is not a joint of the start state"),
    "duplicate_joint": (_replace(REQUEST, "[j1, j2, finger]", "[j1, j2, j1]"),
                        r"4:20: start_state\.joint_state\.name\.2: duplicate joint name 'j1'"),
    "no_goal": (_replace(REQUEST, REQUEST[REQUEST.index("goal_constraints"):], "goal_constraints: []\n"),
                r"goal_constraints: no goal \(an empty list\)"),
    "pose_goal": (_replace(REQUEST, "  - joint_constraints:", "  - position_constraints: [{link_name: hand}]\n    joint_constraints:"),
                  r"goal_constraints\.0\.position_constraints: only joint-space goals"),
    "string_position": (_replace(REQUEST, "position: 1.5", "position: high"),
                        r"goal_constraints\.0\.joint_constraints\.0\.position: expected a number; found 'high'"),
    "list_at_top": ("- 1\n", r"1:1: <top level>: the top level must be a mapping; found list"),
}


BAD = {**{f"scene-{k}": ("scene", *v) for k, v in BAD_SCENES.items()},
       **{f"request-{k}": ("request", *v) for k, v in BAD_REQUESTS.items()}}


@pytest.mark.parametrize("which, text, message", BAD.values(), ids=BAD.keys())
def test_bad_input_is_one_located_line(tmp_path, which, text, message):
    scene_path, request_path = _problem(tmp_path, **{which: text})
    with pytest.raises(ProblemError) as caught:
        read_problem(scene_path, request_path)
    found = str(caught.value)
    bad_file = scene_path if which == "scene" else request_path
    assert "\n" not in found and re.match(rf"{re.escape(str(bad_file))}:\d+:\d+: ", found), found
    assert re.search(message, found), found
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, ScenarioError)


def test_a_missing_or_unreadable_file_is_located(tmp_path):
    scene_path, request_path = _problem(tmp_path)
    with pytest.raises(ProblemError, match=re.escape(f"{tmp_path / 'nope.yaml'}:1:1: problem file not found")):
        read_problem(tmp_path / "nope.yaml", request_path)
    with pytest.raises(ProblemError, match="it is a directory"):
        read_problem(scene_path, tmp_path)
    request_path.write_bytes(b"a: \xff\n")
    with pytest.raises(ProblemError, match=r":1:4: not UTF-8 text"):
        read_problem(scene_path, request_path)


def test_an_empty_world_has_no_obstacles(tmp_path):
    problem = read_problem(*_problem(tmp_path, scene="world: {}\n"))
    assert problem.obstacles == ()


FAMILIES = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"]
PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.mark.slow
def test_all_700_real_panda_problems():
    """MotionBenchMaker as fetched by ``python -m toolbox.datasets fetch motionbenchmaker``.

    About 7 s on 2 cores: the bounded YAML reader composes in pure Python (~10 ms a file).
    """
    try:
        root = dataset_path("motionbenchmaker")
    except DatasetNotFound:
        pytest.skip("motionbenchmaker is not in the cache")
    folders = sorted((root / "panda" / "problems").iterdir())
    assert [f.name for f in folders] == FAMILIES
    with ProcessPoolExecutor(max_workers=2) as pool:  # the problems come back pickled: plain data
        families = list(pool.map(read_family, folders))
    for folder, problems in zip(folders, families):
        assert [p.index for p in problems] == list(range(1, 101)), folder
        for p in problems:
            assert p.joint_names == PANDA_ARM and p.group == "panda_arm"
            assert tuple(p.start) == PANDA_ARM + ("panda_finger_joint1", "panda_finger_joint2")
            assert np.isfinite(p.start_positions()).all() and np.isfinite(p.goal_positions()).all()
            assert p.obstacles and {o.kind for o in p.obstacles} <= {"box", "cylinder"}
            assert all(np.isfinite(o.transform()).all() for o in p.obstacles)
