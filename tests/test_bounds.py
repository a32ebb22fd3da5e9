"""Every count and size of a scenario is bounded, and impossible values are refused as it loads.

Each case writes a scenario (and the files it names) into ``tmp_path`` and expects one located
line, ``FILE:LINE:COL: key: message``, whose position is that of the key's value in the file.
A selection also goes through ``python -m toolbox.run``: exit 2, the same one line, nothing in
the output folder. The field reference must show the bounds.
"""

from __future__ import annotations

import copy
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest
import yaml

from toolbox.parallel import WorkerPool, make_executor
from toolbox.workload import MAX_WORKERS, worker_count
from toolbox.scenario import ScenarioError, load_scenario
from toolbox.scenario.reference import _constraints, models, reference_markdown

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "robots" / "toolbox_iiwa14" / "urdf" / "iiwa14_primitive.urdf"
CRATE = (ROOT / "scenarios" / "meshes" / "crate.obj").read_text()

BASE = {"name": "bounds", "random_seed": 1, "train": 20, "test": 10, "slots": 3,
        "methods": [{"kind": "static_greedy"}]}
SYNTHETIC = {**BASE, "domain": {"kind": "synthetic", "n_actions": 12, "n_groups": 4}}
MANIPULATION = {**BASE, "domain": {"kind": "manipulation"}}
NAVIGATION = {**BASE, "domain": {"kind": "navigation"}}
TERRAIN = [{"name": "road"}, {"name": "grass"}, {"name": "brush"}, {"name": "woods"},
           {"name": "water", "lethal": True}, {"name": "building", "lethal": True}]


def _merged(base: dict, changes: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _fixed(**obstacle) -> dict:
    return {"domain": {"obstacles": {"fixed": [{"name": "thing", "position_m": [0.5, -0.5, 0.1], **obstacle}]}}}


def _mesh(tmp_path: Path, vertex: str) -> dict:
    mesh = tmp_path / "crate.obj"
    mesh.write_text(CRATE.replace("v  0.5  0.5 0.8\n", f"v {vertex}\n"))
    return _fixed(shape="mesh", file=str(mesh), scale=[0.15, 0.15, 0.2])


def _urdf(tmp_path: Path, old: str, new: str) -> dict:
    urdf = tmp_path / "arm.urdf"
    text = URDF.read_text()
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    return {"domain": {"robot": {"model": str(urdf)}}}


LIMIT_2 = 'lower="-2.09439510239" upper="2.09439510239"'
COLLISION = '<collision><geometry><mesh filename="{mesh}"/></geometry></collision>\n  </link>'


def _urdf_mesh(tmp_path: Path) -> dict:
    mesh = tmp_path / "link.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 inf\nf 1 2 3\n")
    return _urdf(tmp_path, "</link>", COLLISION.format(mesh=mesh))


def _sdf_robot(tmp_path: Path) -> dict:
    sdf = tmp_path / "arm.sdf"
    sdf.write_text('<?xml version="1.0"?>\n<sdf version="1.9"><model name="arm">\n'
                   '<link name="base"/><link name="tip"/>\n'
                   '<joint name="j1" type="revolute"><parent>base</parent><child>tip</child>\n'
                   '<axis><xyz>0 0 1</xyz><limit><lower>1.5</lower>\n<upper>-1.5</upper></limit></axis>\n'
                   '</joint></model></sdf>\n')
    return {"domain": {"robot": {"model": str(sdf), "base_link": "base", "tool_frame": None}}}


# (id, base, changes or a function of tmp_path giving them, key, the message's start)
CASES = [
    # whole runs: environments x actions x stored numbers, closed-loop steps, delays
    ("synthetic-every-field-at-its-maximum", SYNTHETIC, {"train": 1_000_000, "test": 1_000_000, "domain": {
        "n_actions": 10_000, "n_groups": 10_000, "n_features": 1000, "penalty": 1e6, "score_noise": 1000,
        "delay_s": 10}}, "train", "(train + test = 2000000 environments) x 10001 actions (domain.n_actions "
     "+ 1 reference) = 2e+10 evaluations; at most 2e+07 fit one run on a 24 GB, 2-core machine"),
    ("synthetic-stored-features", SYNTHETIC, {"train": 1_000_000, "test": 1_000_000, "domain": {
        "n_actions": 2, "n_groups": 1, "n_features": 1000}}, "train",
     "(train + test = 2000000 environments) x 3 actions x 20 numbers each (17 features and 3 outcomes) "
     "= 2.12e+09 stored numbers; at most 5e+08"),
    ("synthetic-delay", SYNTHETIC, {"train": 10_000, "test": 10_000, "domain": {"delay_s": 10}}, "train",
     "(train + test = 20000 environments) x 10 s (domain.delay_s) = 2e+05 s of delay; at most 86400 s"),
    ("synthetic-more-groups-than-actions", SYNTHETIC, {"domain": {"n_groups": 13}}, "domain.n_groups",
     "must be <= n_actions (12): every group needs an action; found 13"),
    ("methods-beyond-64", SYNTHETIC, {"methods": [{"kind": "static_greedy", "name": f"m{i}"} for i in range(65)]},
     "methods", "List should have at most 64 items after validation, not 65"),
    ("closed-loop-budgets-beyond-32", SYNTHETIC, {"evaluation": {"closed_loop_slots": [3] * 33}},
     "evaluation.closed_loop_slots", "List should have at most 32 items after validation, not 33"),
    ("navigation-library-times-environments", NAVIGATION, {"train": 2400, "test": 580, "domain": {
        "library": {"n_curvature_levels": 101}}}, "train", "(train + test = 2980 environments) x 10201 "
     "actions (domain.library.n_curvature_levels²) = 3.04e+07 evaluations; at most 2e+07"),
    ("navigation-per-path-features", NAVIGATION, {"train": 2400, "test": 580, "domain": {
        "library": {"n_curvature_levels": 61}, "textons": {"n_textons": 256},
        "features": {"kind": "rover_frame", "per_action": True}}}, "train",
     "(train + test = 2980 environments) x 3721 actions x 261 numbers each (3 outcomes + "
     "domain.textons.n_textons + 2) = 2.9e+09 stored numbers; at most 5e+08"),
    ("navigation-closed-loop-steps", NAVIGATION, {"train": 1, "test": 20_000, "domain": {"rover": {"max_steps": 10_000}}},
     "test", "20000 closed-loop runs x 1 budgets x 10000 steps (domain.rover.max_steps) = 2e+08 steps "
     "per policy; at most 1e+07"),
    ("navigation-dagger-steps", NAVIGATION, {"evaluation": {"dagger_rounds": 20, "dagger_runs": 100_000}},
     "evaluation.dagger_runs", "20 rounds x 100000 runs x 150 steps (domain.rover.max_steps) = 3e+08 steps"),
    ("navigation-concat-training-matrix", NAVIGATION, {"train": 2400, "test": 580, "slots": 30, "domain": {
        "features": {"kind": "rover_frame", "per_action": True}}, "methods": [{"kind": "conseqopt_regressor"}]},
     "methods.0", "its training matrix is train x actions x features x slots (aggregate: concat) = 2400 x "
     "961 x 27 x 30 = 1.87e+09 numbers; at most 5e+08: set max_train_actions, aggregate: min"),
    ("navigation-derived-features", NAVIGATION, {"methods": [{"kind": "sort_first_slot"}]}, "methods.0",
     "the domain gives no per-action features (domain.features.per_action), and deriving them from its 78 "
     "context features for 961 actions would take 1.46e+09 numbers; at most 5e+07"),
    # manipulation counts
    ("seeds-n_left", MANIPULATION, {"domain": {"seeds": {"n_left": 1_000_000_000}}}, "domain.seeds.n_left",
     "Input should be less than or equal to 1000; found 1000000000"),
    ("optimizer-max_iterations", MANIPULATION, {"domain": {"optimizer": {"kind": "chomp", "max_iterations": 10**12}}},
     "domain.optimizer.max_iterations", "Input should be less than or equal to 10000; found 1000000000000"),
    ("optimizer-work", MANIPULATION, {"domain": {"optimizer": {"kind": "chomp", "max_iterations": 10_000},
                                                 "seeds": {"n_waypoints": 1000}}}, "domain.optimizer.max_iterations",
     "max_iterations x seeds.n_waypoints x (1 + edge_samples) = 10000 x 1000 x 1 = 1e+07 waypoint-iterations "
     "per seed; at most 5e+06"),
    ("clutter-n_boxes", MANIPULATION, {"domain": {"obstacles": {"families": [{"kind": "clutter", "n_boxes": [3, 10**9]}]}}},
     "domain.obstacles.families.0.n_boxes.1", "Input should be less than or equal to 100; found 1000000000"),
    ("clutter-n_boxes-negative", MANIPULATION, {"domain": {"obstacles": {"families": [{"kind": "clutter", "n_boxes": [-3, 2]}]}}},
     "domain.obstacles.families.0.n_boxes.0", "Input should be greater than or equal to 0; found -3"),
    ("clutter-n_boxes-inverted", MANIPULATION, {"domain": {"obstacles": {"families": [{"kind": "clutter", "n_boxes": [5, 2]}]}}},
     "domain.obstacles.families.0.n_boxes", "must be (low, high) with low <= high; found [5, 2]"),
    ("ik_restarts", MANIPULATION, {"domain": {"rejection": {"ik_restarts": 10**9}}}, "domain.rejection.ik_restarts",
     "Input should be less than or equal to 100; found 1000000000"),
    ("ik-solves-per-family", MANIPULATION, {"domain": {"rejection": {"ik_restarts": 100, "max_attempts": 1000}}},
     "domain.rejection.ik_restarts", "max_attempts x ik_restarts = 1000 x 100 = 100000 IK solves per family "
     "drawn; at most 10000"),
    ("n_waypoints", MANIPULATION, {"domain": {"seeds": {"n_waypoints": 10**9}}}, "domain.seeds.n_waypoints",
     "Input should be less than or equal to 1000; found 1000000000"),
    ("dense-check-step", MANIPULATION, {"domain": {"dense_check_step_rad": 1e-9}}, "domain.dense_check_step_rad",
     "Input should be greater than or equal to 0.0001; found 1e-09"),
    ("toppra-grid-gap", MANIPULATION, {"domain": {"postprocess": {"toppra_max_seg_rad": 1e-9}}},
     "domain.postprocess.toppra_max_seg_rad", "Input should be greater than or equal to 0.001; found 1e-09"),
    ("spline-order-above-control-points", MANIPULATION, {"domain": {"optimizer": {
        "kind": "kinematic_trajopt", "spline_order": 8, "num_control_points": 5}}}, "domain.optimizer.spline_order",
     "a B-spline of order 8 needs at least as many control points; num_control_points is 5"),
    ("trajopt-durations-inverted", MANIPULATION, {"domain": {"optimizer": {
        "kind": "kinematic_trajopt", "duration_range_s": [30.0, 0.5]}}}, "domain.optimizer.duration_range_s",
     "must be (low, high) with low <= high; found [30, 0.5]"),
    # manipulation geometry
    ("table-size-negative", MANIPULATION, {"domain": {"table": {"size_m": [0.9, 1.4, -0.05]}}}, "domain.table.size_m.2",
     "Input should be greater than 0; found -0.05"),
    ("target-size-zero", MANIPULATION, {"domain": {"target": {"size_m": [0.05, 0, 0.12]}}}, "domain.target.size_m.1",
     "Input should be greater than 0; found 0"),
    ("target-region-absurd", MANIPULATION, {"domain": {"target": {"x_range_m": [0.58, 1e300]}}},
     "domain.target.x_range_m.1", "Input should be less than or equal to 1000; found 1e+300"),
    ("table-top-absurd", MANIPULATION, {"domain": {"table": {"top_z_m": -1e300}}}, "domain.table.top_z_m",
     "Input should be greater than or equal to -1000; found -1e+300"),
    ("fixed-box-1e300", MANIPULATION, _fixed(shape="box", size_m=[1e300, 0.1, 0.1]),
     "domain.obstacles.fixed.0.size_m.0", "Input should be less than or equal to 1000; found 1e+300"),
    ("fixed-box-far-away", MANIPULATION, _fixed(shape="box", size_m=[0.1, 0.1, 0.1], position_m=[0.5, 1e300, 0.1]),
     "domain.obstacles.fixed.0.position_m.1", "Input should be less than or equal to 1000; found 1e+300"),
    ("fixed-sphere-radius-zero", MANIPULATION, _fixed(shape="sphere", radius_m=0.0),
     "domain.obstacles.fixed.0.radius_m", "Input should be greater than 0; found 0.0"),
    ("wall-height-negative", MANIPULATION, {"domain": {"obstacles": {"families": [{"kind": "door_wall", "height_m": [-1.5, 1.3]}]}}},
     "domain.obstacles.families.0.height_m.0", "Input should be greater than 0; found -1.5"),
    ("door-outside-the-wall", MANIPULATION, {"domain": {"obstacles": {"families": [
        {"kind": "radial_wall", "door_radius_bands_m": [[0.1, 0.2]]}]}}},
     "domain.obstacles.families.0.door_radius_bands_m.0", "the door must cross the wall: [0.1, 0.2] with half"),
    ("door-band-inverted", MANIPULATION, {"domain": {"obstacles": {"families": [
        {"kind": "radial_wall", "door_radius_bands_m": [[0.7, 0.5]]}]}}},
     "domain.obstacles.families.0.door_radius_bands_m.0", "must be (low, high) with low <= high; found [0.7, 0.5]"),
    ("cabinet-without-openings", MANIPULATION, {"domain": {"obstacles": {"families": [{"kind": "cabinet", "openings": []}]}}},
     "domain.obstacles.families.0.openings", "Value should have at least 1 item after validation, not 0"),
    ("mesh-nan-vertex", MANIPULATION, lambda t: _mesh(t, "nan 0.5 0.8"), "domain.obstacles.fixed.0.file",
     "{tmp}/crate.obj:8: vertex 7: 'v nan 0.5 0.8' is not finite"),
    ("mesh-inf-vertex", MANIPULATION, lambda t: _mesh(t, "0.5 -inf 0.8"), "domain.obstacles.fixed.0.file",
     "{tmp}/crate.obj:8: vertex 7: 'v 0.5 -inf 0.8' is not finite"),
    ("mesh-vertex-of-two-numbers", MANIPULATION, lambda t: _mesh(t, "0.5 0.5"), "domain.obstacles.fixed.0.file",
     "{tmp}/crate.obj:8: vertex 7: 'v 0.5 0.5' is not three numbers"),
    ("mesh-vertex-far-once-scaled", MANIPULATION, lambda t: _mesh(t, "0.5 9000 0.8"), "domain.obstacles.fixed.0.file",
     "{tmp}/crate.obj:8: vertex 7: 'v 0.5 9000 0.8' scaled by [0.15, 0.15, 0.2] lies beyond 1000 m"),
    # robot files and limits
    ("urdf-limits-inverted", MANIPULATION, lambda t: _urdf(t, LIMIT_2, 'lower="2.1" upper="-2.1"'), "domain.robot.model",
     "{tmp}/arm.urdf:69: joint 'iiwa_joint_2': lower limit 2.1 is above its upper limit -2.1"),
    ("urdf-limit-nan", MANIPULATION, lambda t: _urdf(t, LIMIT_2, 'lower="nan" upper="2.1"'), "domain.robot.model",
     "{tmp}/arm.urdf:69: joint 'iiwa_joint_2': lower limit 'nan' is not a number"),
    ("urdf-collision-mesh-inf", MANIPULATION, _urdf_mesh, "domain.robot.model",
     "{tmp}/link.obj:4: vertex 4: 'v 0 0 inf' is not finite (a collision mesh of {tmp}/arm.urdf:"),
    ("sdf-limits-inverted", MANIPULATION, _sdf_robot, "domain.robot.model",
     "{tmp}/arm.sdf:5: joint 'j1': lower limit 1.5 is above its upper limit -1.5"),
    ("position-limits-inverted", MANIPULATION, {"domain": {"robot": {
        "position_lower_rad": [1.0] * 7, "position_upper_rad": [0.0] * 7}}}, "domain.robot.position_lower_rad.0",
     "the lower limit 1 of joint 0 is above its upper limit 0"),
    ("velocity-limit-negative", MANIPULATION, {"domain": {"robot": {"velocity_limits_rad_s": [1.0] * 6 + [-1.0]}}},
     "domain.robot.velocity_limits_rad_s.6", "Input should be greater than 0; found -1.0"),
    ("base-pose-absurd", MANIPULATION, {"domain": {"robot": {"base_pose": [0, 0, 1e300, 0, 0, 0]}}},
     "domain.robot.base_pose.2", "Input should be less than or equal to 1000; found 1e+300"),
    ("start-joints-beyond-64", MANIPULATION, {"domain": {"start_q_rad": [0.0] * 65}}, "domain.start_q_rad",
     "Value should have at most 64 items after validation, not 65"),
    # navigation lengths against the cells
    ("library-path-length", NAVIGATION, {"domain": {"library": {"length_m": 1e5}}}, "domain.library.length_m",
     "100000 m is 2e+05 cells of 0.5 m; at most 1024 cells"),
    ("patch-radius", NAVIGATION, {"domain": {"features": {"kind": "paper", "patch_radius_m": 1e4}}},
     "domain.features.patch_radius_m", "10000 m is 2e+04 cells of 0.5 m; at most 1024 cells"),
    ("vegetation-filter-scale", NAVIGATION, {"domain": {"map": {"kind": "procedural", "vegetation": {"feature_size_m": 1000.0}}}},
     "domain.map.vegetation.feature_size_m", "1000 m is 2e+03 cells of 0.5 m; at most 256 cells"),
    ("texton-filter-scale", NAVIGATION, {"domain": {"textons": {"filter_scales_px": [1.0, 1e6]}}},
     "domain.textons.filter_scales_px.1", "Input should be less than or equal to 256; found 1000000.0"),
    ("texture-period", NAVIGATION, {"domain": {"terrain_classes": [{**TERRAIN[0], "texture_period_m": 1e4}, *TERRAIN[1:]]}},
     "domain.terrain_classes.0.texture_period_m", "at most 512 cells (256 m); found 10000"),
    ("maps-cells", NAVIGATION, {"domain": {"map": {"kind": "procedural", "size_cells": 4096, "n_train_maps": 64, "n_test_maps": 64}}},
     "domain.map.n_train_maps", "(n_train_maps + n_test_maps) x size_cells² = 2.15e+09 cells; at most 1.07e+09"),
    ("regime-regions", NAVIGATION, {"domain": {"map": {"kind": "procedural", "regimes": {"region_size_m": 1.0, "kinds": [{"kind": "open"}]}}}},
     "domain.map.regimes.region_size_m", "256² cells x 16384 region sites = 1.07e+09 distances"),
    ("posts-closer-than-cells", NAVIGATION, {"domain": {"map": {"kind": "procedural", "regimes": {"kinds": [{"kind": "posts", "spacing_m": 0.1}]}}}},
     "domain.map.regimes.kinds.0.spacing_m", "at least half a cell (0.25 m); found 0.1"),
    ("rover-margin", NAVIGATION, {"domain": {"rover": {"margin_m": 100.0}}}, "domain.rover.margin_m",
     "100 m from every border leaves no room on a map of 128 x 128 m"),
    ("rover-start-goal-distance", NAVIGATION, {"domain": {"rover": {"min_start_goal_distance_m": 500.0,
                                                                    "max_start_goal_distance_m": 600.0}}},
     "domain.rover.min_start_goal_distance_m", "no start and goal 500 m apart fit on the map (its diagonal "
     "inside margin_m is 166.9 m)"),
    ("rover-distances-inverted", NAVIGATION, {"domain": {"rover": {"max_start_goal_distance_m": 20.0}}},
     "domain.rover.max_start_goal_distance_m", "must be >= min_start_goal_distance_m (40); found 20"),
    ("rectangles-inverted", NAVIGATION, {"domain": {"map": {"kind": "procedural", "obstacles": [{"kind": "rectangles", "side_min_m": 5.0,
                                                                           "side_max_m": 4.0}]}}},
     "domain.map.obstacles.0.side_max_m", "must be >= side_min_m (5); found 4"),
    ("roads", NAVIGATION, {"domain": {"map": {"kind": "procedural", "roads": {"count": 10**9}}}}, "domain.map.roads.count",
     "Input should be less than or equal to 1000; found 1000000000"),
]
IDS = [c[0] for c in CASES]


def _write(tmp_path: Path, base: dict, changes) -> Path:
    changes = changes(tmp_path) if callable(changes) else changes
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_merged(base, changes), sort_keys=False))
    return path


def _located(path: Path, key: str) -> str:
    """``FILE:LINE:COL: key: `` with the position of ``key``'s value in the file."""
    node = yaml.compose(path.read_text())
    for part in key.split("."):
        node = node.value[int(part)] if isinstance(node, yaml.SequenceNode) else next(
            v for k, v in node.value if k.value == part)
    return f"{path}:{node.start_mark.line + 1}:{node.start_mark.column + 1}: {key}: "


def _refused(tmp_path: Path, case) -> tuple[Path, str]:
    _, base, changes, key, message = case
    path = _write(tmp_path, base, changes)
    expected = _located(path, key) + message.format(tmp=tmp_path)
    with pytest.raises(ScenarioError, match="^" + re.escape(expected)) as info:
        load_scenario(path)
    assert len(info.value.problems) == 1, str(info.value)
    return path, str(info.value)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_an_impossible_value_is_one_located_line_at_load(tmp_path, case):
    _refused(tmp_path, case)


def _run(*args, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "toolbox.run", *map(str, args)], capture_output=True,
                          text=True, timeout=600, cwd=cwd)


CLI = ["synthetic-every-field-at-its-maximum", "seeds-n_left", "fixed-box-1e300", "mesh-nan-vertex",
       "urdf-limits-inverted", "navigation-closed-loop-steps"]


@pytest.mark.parametrize("name", CLI)
def test_the_run_command_refuses_it_and_writes_nothing(tmp_path, name):
    path, message = _refused(tmp_path, CASES[IDS.index(name)])
    out = tmp_path / "out"
    done = _run(path, "--out", out, cwd=tmp_path)
    assert (done.returncode, done.stdout, done.stderr) == (2, "", message + "\n")
    assert not out.exists() and not (tmp_path / "reports").exists()


def test_a_scene_file_mesh_of_nan_is_refused_before_the_run_writes(tmp_path):
    mesh = tmp_path / "crate.obj"
    mesh.write_text(CRATE.replace("v  0.5  0.5 0.8\n", "v nan 0.5 0.8\n"))
    scene = tmp_path / "scene.sdf"
    scene.write_text('<?xml version="1.0"?>\n<sdf version="1.9"><model name="m"><static>true</static>\n'
                     '<link name="l"><collision name="c"><pose>0.7 0 0.2 0 0 0</pose><geometry><mesh>'
                     '<uri>crate.obj</uri><scale>0.1 0.1 0.1</scale></mesh></geometry></collision></link>\n'
                     '</model></sdf>\n')
    q = [0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
    path = _write(tmp_path, {**MANIPULATION, "train": 1, "test": 1, "slots": 1}, {"domain": {
        "scenes": {"kind": "scene_files", "start_rad": q, "goal_rad": q, "train": [str(scene)],
                   "test": [str(scene)]}, "fallback": {"enabled": False}}})
    out = tmp_path / "out"
    done = _run(path, "--out", out, "--workers", 1, cwd=tmp_path)
    expected = (_located(path, "domain.scenes.train.0") + f"{mesh}:8: vertex 7: 'v nan 0.5 0.8' is not "
                f"finite (a mesh of {scene})\n")
    assert (done.returncode, done.stdout, done.stderr) == (2, "", expected)
    assert not out.exists()


@pytest.mark.parametrize("workers", ["0", "100000", str(MAX_WORKERS + 1)])
def test_workers_on_the_command_line_are_bounded_like_the_scenarios(tmp_path, workers):
    path = _write(tmp_path, SYNTHETIC, {})
    out = tmp_path / "out"
    done = _run(path, "--out", out, "--workers", workers, cwd=tmp_path)
    assert (done.returncode, done.stdout) == (2, "")
    assert done.stderr == f"--workers must be in [1, {MAX_WORKERS}]; found {workers}\n"
    assert not out.exists()


def test_the_executor_and_the_benchmarks_refuse_too_many_workers():
    with pytest.raises(ValueError, match=re.escape(f"workers must be in [1, {MAX_WORKERS}]; found 100000")):
        with make_executor(100_000):
            pass
    assert worker_count("2") == 2
    with pytest.raises(Exception, match=re.escape(f"must be in [1, {MAX_WORKERS}]; found 513")):
        worker_count("513")


def test_a_pool_starts_no_more_processes_than_tasks():
    pool = WorkerPool(8)
    try:
        futures = [pool.submit(abs, -i) for i in range(2)]
        assert [f.result(timeout=120) for f in futures] == [0, 1]
        assert len(pool._pool._processes) <= 2
    finally:
        pool.shutdown()


def test_every_shipped_scenario_still_loads_within_the_bounds():
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        assert load_scenario(path).name == yaml.safe_load(path.read_text())["name"]


EXEMPT = {"problem_seed", "split_seed", "library_seed"}
"""Seeds: any integer names a random stream (the YAML reader bounds its length)."""


def _numeric(annotation) -> bool:
    if annotation in (int, float):
        return True
    args = [a for a in typing.get_args(annotation) if a is not Ellipsis and a is not type(None)]
    return any(_numeric(a) for a in args)


def test_every_number_of_a_scenario_has_an_upper_bound_in_the_reference():
    reference = reference_markdown()
    unbounded = []
    for model in models():
        if model.__module__ == "toolbox.scenario.claims":  # the paper's figures, not run settings
            continue
        for name, field in model.model_fields.items():
            if _numeric(field.annotation) and name not in EXEMPT:
                constraints = _constraints(field)
                if "≤" not in constraints and "<" not in constraints:
                    unbounded.append(f"{model.__name__}.{name}")
                assert constraints in reference
    assert unbounded == []


def test_the_reference_shows_element_bounds():
    rows = reference_markdown().splitlines()

    def row(key: str, start: str) -> str:
        return next(r for r in rows if r.startswith(f"| `{key}` | {start}"))

    assert "| each ≥ 0, each ≤ 100 |" in row("n_boxes", "list of int | `[3, 8]`")
    assert "| max length 64, each ≥ -1000.0, each ≤ 1000.0 |" in row("position_lower_rad", "list of float or null")
    assert "| ≥ 0, ≤ 1000 |" in row("n_left", "int")
    assert "| max length 1000 |" in row("fixed", "list of `FixedBox`")


def test_map_files_too_small_for_the_rover_are_refused_before_the_run_writes(tmp_path):
    from PIL import Image

    Image.new("RGB", (32, 32), (110, 160, 70)).save(tmp_path / "overhead.png")
    Image.new("RGB", (32, 32), (1, 2, 3)).save(tmp_path / "classes.png")
    path = _write(tmp_path, NAVIGATION, {"domain": {
        "map": {"kind": "class_map_files", "overhead_png": "overhead.png", "class_map_png": "classes.png",
                "legend": [{"colour_rgb": [1, 2, 3], "terrain": "grass"}]},
        "rover": {"min_start_goal_distance_m": 40.0}}})
    load_scenario(path)  # the map files are fine; their size is read when the domain is built
    out = tmp_path / "out"
    done = _run(path, "--out", out, "--workers", 1, cwd=tmp_path)
    expected = (_located(path, "domain.rover.min_start_goal_distance_m") + "no start and goal 40 m "
                "apart fit on the map (its diagonal inside margin_m is 8.485 m)\n")
    assert (done.returncode, done.stdout, done.stderr) == (2, "", expected)
    assert not out.exists()


def test_a_limit_given_against_the_models_other_limit_is_refused_before_drake_asserts(tmp_path):
    path = _write(tmp_path, {**MANIPULATION, "train": 1, "test": 1, "slots": 1},
                  {"domain": {"robot": {"position_lower_rad": [3.0] + [0.0] * 6}}})
    load_scenario(path)  # the model's own limits are read when the robot is built
    out = tmp_path / "out"
    done = _run(path, "--out", out, "--workers", 1, cwd=tmp_path)
    expected = (_located(path, "domain.robot.position_lower_rad") + "joint iiwa_joint_1: the lower "
                "position limit 3 (given here) is above the upper one 2.96706 (of "
                "package://toolbox_robots/toolbox_iiwa14/urdf/iiwa14_primitive.urdf)\n")
    assert (done.returncode, done.stdout, done.stderr) == (2, "", expected)
    assert not out.exists()
