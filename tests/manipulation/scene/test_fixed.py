"""Obstacles written out in the scenario (``domain.obstacles.fixed``): they join every sampled
scene and its certificate, the procedural table can give way to one's own, and bad entries
stop the load with one located line."""

from __future__ import annotations

import re

import numpy as np
import pytest

from toolbox.manipulation.judge.certify import certify
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.scene.fixed import FixedBox, rpy_to_quaternion
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.scene.procedural import sample_scene
from toolbox.scenario import ScenarioError, load_scenario

SEED = np.random.SeedSequence(2024)
EMPTY_CLUTTER = {"families": [{"kind": "clutter", "n_boxes": [0, 0]}]}


def _config(obstacles=None, **domain) -> ManipulationConfig:
    data = {"seeds": {"n_left": 2, "n_right": 2, "n_waypoints": 24},
            "optimizer": {"kind": "chomp", "max_iterations": 40}, "fallback": {"enabled": False},
            "target": {"x_range_m": [0.68, 0.68], "y_range_m": [0.0, 0.0]},
            "start_yaw_range_rad": [1.2, 1.2], "obstacles": obstacles or EMPTY_CLUTTER, **domain}
    return ManipulationConfig.model_validate(data)


def test_rpy_gives_drakes_quaternion():
    from pydrake.math import RollPitchYaw

    for rpy in ((0.3, -0.2, 1.1), (0.0, 0.0, -2.5), (1.4, 0.7, 0.0)):
        q = RollPitchYaw(*rpy).ToQuaternion()
        ours = np.array(rpy_to_quaternion(*rpy))
        drake = np.array([q.w(), q.x(), q.y(), q.z()])
        np.testing.assert_allclose(ours * np.sign(ours[0]), drake * np.sign(drake[0]), atol=1e-12)


def test_a_yaw_only_box_keeps_the_yaw_form_and_others_a_quaternion():
    flat = FixedBox(name="a", position_m=(1, 0, 0), size_m=(1, 1, 1), rpy_rad=(0, 0, 0.5)).obstacle()
    tilted = FixedBox(name="b", position_m=(1, 0, 0), size_m=(1, 1, 1), rpy_rad=(0.1, 0, 0)).obstacle()
    assert flat.name == "fixed_a" and flat.is_yaw_only and flat.yaw_rad == 0.5
    assert not tilted.is_yaw_only
    np.testing.assert_allclose(tilted.quaternion_wxyz, rpy_to_quaternion(0.1, 0, 0))


def test_a_scene_of_table_target_and_fixed_obstacles_only():
    fixed = [{"shape": "sphere", "name": "ball", "position_m": [0.3, -0.6, 0.1], "radius_m": 0.05}]
    scene, _ = sample_scene(_config({**EMPTY_CLUTTER, "fixed": fixed}), "train", 0, SEED)
    assert [b.name for b in scene.boxes] == ["table", "target", "fixed_ball"]


def test_a_fixed_obstacle_on_the_straight_path_reaches_scene_and_certificate():
    """The same stream without and with a box on the straight line's tool path: same start and
    goal, the straight line certified in the first and refused in the second."""
    free_config = _config()
    free, _ = sample_scene(free_config, "test", 0, SEED)
    domain = ManipulationDomain(free_config, 1)
    straight = domain.seeds(free).straight.waypoints
    assert certify(domain.certifier(free), straight).success
    kin = domain._kin
    q_mid = 0.5 * (free.q_start + free.q_goal)
    p_mid = [float(x) for x in kin.tool_positions(q_mid[None])[0]]
    fixed = [{"shape": "box", "name": "block", "position_m": p_mid, "size_m": [0.12, 0.12, 0.12]}]
    config = _config({**EMPTY_CLUTTER, "fixed": fixed})
    blocked, _ = sample_scene(config, "test", 0, SEED)
    assert blocked.boxes[-1].name == "fixed_block" and blocked.boxes[:-1] == free.boxes
    np.testing.assert_array_equal(blocked.q_start, free.q_start)
    np.testing.assert_allclose(blocked.q_goal, free.q_goal, atol=1e-9)  # the same IK solve
    blocked_domain = ManipulationDomain(config, 1)
    assert not certify(blocked_domain.certifier(blocked), straight).success  # Drake's checker
    assert clearance(kin, straight, blocked.obstacle_set()).min() < 0.0  # CHOMP's obstacles


def test_ones_own_table_replaces_the_procedural_one():
    fixed = [{"shape": "box", "name": "table", "position_m": [0.7, 0.0, 0.2],
              "size_m": [0.8, 1.2, 0.1]}]
    config = _config({**EMPTY_CLUTTER, "fixed": fixed}, table={"add_box": False, "top_z_m": 0.25})
    scene, _ = sample_scene(config, "train", 0, SEED)
    assert [b.name for b in scene.boxes] == ["target", "fixed_table"]
    assert scene.target.center_m[2] == pytest.approx(0.25 + scene.target.size_m[2] / 2)


def test_a_target_drawn_into_a_fixed_obstacle_is_redrawn():
    post = [{"shape": "cylinder", "name": "post", "position_m": [0.68, 0.0, 0.3], "radius_m": 0.05,
             "length_m": 0.6}]
    config = _config({**EMPTY_CLUTTER, "fixed": post},
                     target={"x_range_m": [0.6, 0.76], "y_range_m": [-0.25, 0.25]},
                     start_yaw_range_rad=[-1.0, 1.0])
    for i in range(3):
        scene, _ = sample_scene(config, "train", i, np.random.SeedSequence(i))
        x, y, _ = scene.target.center_m
        assert np.hypot(x - 0.68, y) > 0.05 + 0.025 - 2e-3


BASE = """\
name: fixed
random_seed: 1
train: 2
test: 2
slots: 1
domain:
  kind: manipulation
  obstacles:
    fixed:
      - {ENTRY}
methods:
  - {kind: static_greedy}
"""
GOOD = "{shape: box, name: shelf, position_m: [1.0, 0, 0.4], size_m: [0.3, 0.9, 0.02]}"
BAD = [
    ("unknown_shape", GOOD.replace("box", "boxx"),
     ":10:17: domain.obstacles.fixed.0.shape: unknown shape 'boxx' (did you mean 'box'?); expected one of box, cylinder, sphere, mesh"),
    ("both_orientations", GOOD[:-1] + ", rpy_rad: [0, 0, 1], quaternion_wxyz: [1, 0, 0, 0]}",
     "domain.obstacles.fixed.0.quaternion_wxyz: give rpy_rad or quaternion_wxyz, not both"),
    ("non_unit_quaternion", GOOD[:-1] + ", quaternion_wxyz: [1, 1, 0, 0]}",
     "domain.obstacles.fixed.0.quaternion_wxyz: must have unit norm (within 1e-06); found norm 1.41421"),
    ("negative_size", GOOD.replace("0.9", "-0.9"),
     "domain.obstacles.fixed.0.size_m.1: Input should be greater than 0; found -0.9"),
    ("zero_radius", "{shape: sphere, name: ball, position_m: [1, 0, 0], radius_m: 0}",
     "domain.obstacles.fixed.0.radius_m: Input should be greater than 0; found 0"),
    ("misspelt_key", "{shape: sphere, name: ball, position_m: [1, 0, 0], radius: 0.1}",
     "domain.obstacles.fixed.0.radius: unknown key (did you mean 'radius_m'?)"),
    ("no_shape", "{name: ball, position_m: [1, 0, 0], radius_m: 0.1}",
     "domain.obstacles.fixed.0: missing 'shape' (one of box, cylinder, sphere, mesh)"),
    ("missing_mesh", "{shape: mesh, name: bowl, position_m: [1, 0, 0], file: nowhere.obj}",
     "domain.obstacles.fixed.0.file: file not found: "),
    ("flat_mesh", "{shape: mesh, name: sheet, position_m: [1, 0, 0], file: flat.obj}",
     "domain.obstacles.fixed.0.file: Convex 'fixed_sheet': vertices_m span no volume"),
    ("repeated_name", GOOD + "\n      - " + GOOD,
     "domain.obstacles.fixed: the name 'shelf' is given twice; names must be unique"),
    ("no_support", GOOD + "\n  table: {add_box: false}",
     "domain.table.top_z_m: with table.add_box false the target stands at top_z_m = 0 m on the "
     "fixed obstacles, but no fixed obstacle is under the target region's corner (0.58, -0.3)"),
]


@pytest.mark.parametrize("text, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_fixed_obstacles_give_one_located_line(tmp_path, text, message):
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = tmp_path / "fixed.yaml"
    path.write_text(BASE.replace("{ENTRY}", text))
    with pytest.raises(ScenarioError, match=re.escape(message)) as error:
        load_scenario(path)
    assert all(line.startswith(f"{path}:") for line in str(error.value).splitlines())


def test_the_good_entry_loads(tmp_path):
    path = tmp_path / "fixed.yaml"
    path.write_text(BASE.replace("{ENTRY}", GOOD))
    assert load_scenario(path).domain.obstacles.fixed[0].obstacle().name == "fixed_shelf"


def test_a_fixed_mesh_is_its_hull_in_the_scene_and_the_certificate(tmp_path):
    """A mesh box (an OBJ cube) on the straight path stops the straight line in Drake's
    checker and in CHOMP's distance, like the box primitive it is."""
    from toolbox.manipulation.scene.obstacles import Convex

    cube = tmp_path / "cube.obj"
    corners = [(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
    faces = ["1 2 4 3", "5 7 8 6", "1 5 6 2", "3 4 8 7", "1 3 7 5", "2 6 8 4"]
    cube.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(f"f {f}\n" for f in faces))
    free_config = _config()
    free, _ = sample_scene(free_config, "test", 0, SEED)
    domain = ManipulationDomain(free_config, 1)
    straight = domain.seeds(free).straight.waypoints
    kin = domain._kin
    p_mid = [float(x) for x in kin.tool_positions((0.5 * (free.q_start + free.q_goal))[None])[0]]
    fixed = [{"shape": "mesh", "name": "crate", "position_m": p_mid, "file": str(cube),
              "scale": [0.12, 0.12, 0.12], "rpy_rad": [0.0, 0.0, 0.3]}]
    config = _config({**EMPTY_CLUTTER, "fixed": fixed})
    blocked, _ = sample_scene(config, "test", 0, SEED)
    crate = blocked.boxes[-1]
    assert isinstance(crate, Convex) and crate.name == "fixed_crate" and len(crate.vertices_m) == 8
    assert not certify(ManipulationDomain(config, 1).certifier(blocked), straight).success
    assert clearance(kin, straight, blocked.obstacle_set()).min() < 0.0
    assert "drake:declare_convex" in blocked.to_sdf()


def _cube(path, half=0.5):
    corners = [(x, y, z) for x in (-half, half) for y in (-half, half) for z in (-half, half)]
    faces = ["1 2 4 3", "5 7 8 6", "1 5 6 2", "3 4 8 7", "1 3 7 5", "2 6 8 4"]
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in corners)
                    + "".join(f"f {f}\n" for f in faces))
    return path


def test_a_fixed_mesh_is_in_the_key_by_content_and_travels_with_the_bundle(tmp_path):
    import json
    import shutil

    from toolbox.model import Planner, _manifest, save_bundle
    from toolbox.scenario import Scenario

    def config(path):
        return _config({**EMPTY_CLUTTER, "fixed": [{"shape": "mesh", "name": "crate", "file": str(path),
                                                    "position_m": [1.2, 0.6, 0.1], "scale": [0.1, 0.1, 0.1]}]})

    def key(path):
        return json.dumps(ManipulationDomain(config(path), 1).evaluation_key(), sort_keys=True)

    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = _cube(tmp_path / "a" / "crate.obj")
    shutil.copy(first, tmp_path / "b" / "crate.obj")
    assert key(first) == key(tmp_path / "b" / "crate.obj") and str(tmp_path) not in key(first)
    assert key(_cube(tmp_path / "b" / "crate.obj", half=0.6)) != key(first)
    scenario = Scenario.model_validate({"name": "mesh", "random_seed": 1, "train": 2, "test": 2,
                                        "slots": 1, "domain": config(first).model_dump(mode="json"),
                                        "methods": [{"kind": "static_greedy"}]})
    domain = ManipulationDomain(scenario.domain, 1)
    folder = tmp_path / "run" / "model"
    save_bundle(folder, scenario, domain, [], None)
    original = domain.evaluation_key()
    first.unlink()
    planner = Planner(folder, _manifest(folder), {"name": "none"}, None)
    assert planner.domain.evaluation_key() == original
    assert (folder / "data_obstacles_fixed_0_file.obj").is_file()


def test_a_scene_that_fails_to_load_leaves_no_stale_model(tmp_path):
    """The robot model shared by scenes from files: a scene whose mesh vanished raises, and the
    scene asked for next (even the one loaded before) gets its own obstacles again."""
    from toolbox.manipulation.scene.obstacles import Box
    from toolbox.manipulation.scene.geometry import convex_from_mesh
    from toolbox.manipulation.scene.procedural import Scene

    domain = ManipulationDomain(_config(), 1)
    q = np.array(domain.config.start_q_rad)
    hand = tuple(float(x) for x in domain._kin.tool_positions(q[None])[0])
    around_hand = Scene("query", 0, "x", (Box("block", hand, (0.3, 0.3, 0.3)),), None, q, q)
    mesh = _cube(tmp_path / "gone.obj")
    broken = Scene("query", 1, "x", (convex_from_mesh("gone", str(mesh), 0.1, (2.0, 0, 0)),), None, q, q)
    assert not domain.scene_model(around_hand).checker.CheckConfigCollisionFree(q)
    mesh.unlink()
    with pytest.raises(RuntimeError):
        domain.scene_model(broken)
    assert not domain.scene_model(around_hand).checker.CheckConfigCollisionFree(q)
