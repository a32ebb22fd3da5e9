"""Large MoveIt planning scenes: a scene of 1000 primitives loads, is checked and gives the
features a selection needs with a number of Drake operations that does not grow with the scene;
the models it uses answer as the whole scene's does; hostile values and a scene over the
primitive cap are one located line each, with no warning."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests.manipulation.scene.test_moveit import _request, _scenario, write_problems
from toolbox.datasets import ProblemError, read_problem
from toolbox.datasets.moveit_file import MAX_PRIMITIVES
from toolbox.manipulation import domain as domain_module
from toolbox.manipulation.robot import plant as robot
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.scene.moveit import scene_of_problem
from toolbox.manipulation.scene.endpoints import check_model
from toolbox.manipulation.robot.configuration import configuration_problem
from toolbox.manipulation.scene.config import MoveItProblems
from toolbox.manipulation.scene.shapes import obstacles_to_sdf

KINDS = (("box", "[0.05, 0.03, 0.04]"), ("cylinder", "[0.06, 0.02]"), ("sphere", "[0.025]"))


def write_scene(path: Path, n: int, seed: int = 0, radius_m=(0.95, 1.6)) -> Path:
    """A MoveIt planning scene (MotionBenchMaker's layout) of ``n`` primitives of every kind,
    turned about any axis, in a ring around the arm's base (``radius_m`` from it)."""
    rng = np.random.default_rng(seed)
    lines = ["name: many", "world:", "  collision_objects:"]
    for i in range(n):
        r, a, z = rng.uniform(*radius_m), rng.uniform(-np.pi, np.pi), rng.uniform(-0.2, 1.4)
        position = ", ".join(repr(float(v)) for v in (r * np.cos(a), r * np.sin(a), z))
        q = rng.normal(size=4)
        orientation = ", ".join(repr(float(v)) for v in q / np.linalg.norm(q))
        kind, dimensions = KINDS[i % 3]
        lines += [f"    - id: o{i}", "      header: {frame_id: world}", "      primitives:",
                  f"        - type: {kind}", f"          dimensions: {dimensions}",
                  "      primitive_poses:", f"        - position: [{position}]",
                  f"          orientation: [{orientation}]"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _request_file(tmp_path: Path) -> Path:
    path = tmp_path / "request.yaml"
    path.write_text(_request(0.3))
    return path


@pytest.fixture(scope="module")
def domain():
    config = ManipulationConfig(seeds=SeedLibraryConfig(n_left=1, n_right=1, n_direct=1, n_waypoints=12),
                                optimizer=ChompConfig(max_iterations=5))
    return ManipulationDomain(config, random_seed=0)


class _Counts:
    """Calls of the Drake operations a scene costs: robot models built (and how many obstacles
    each parsed) and shapes added one by one to a built model."""

    def __init__(self, monkeypatch) -> None:
        self.builds: list[int] = []
        self.added = 0
        build, load = robot.build_scene_model, robot.load_scene

        def counted_build(scene_sdf, *args, **kwargs):
            self.builds.append(0 if scene_sdf is None else scene_sdf.count("<collision"))
            return build(scene_sdf, *args, **kwargs)

        def counted_load(model, scene_sdf):
            self.added += scene_sdf.count("<collision")
            return load(model, scene_sdf)

        monkeypatch.setattr(domain_module, "build_scene_model", counted_build)
        monkeypatch.setattr(domain_module, "load_scene", counted_load)


@pytest.mark.parametrize("n", [250, 1000])
def test_a_large_scene_loads_with_drake_operations_that_do_not_grow_with_it(tmp_path, monkeypatch, domain, n):
    """The query (read, start and goal checked) adds a few near obstacles to the robot-only
    model whatever the scene's size; the scene's own model is one robot parse holding every
    obstacle once (no visuals), built only when an evaluation needs it."""
    counts = _Counts(monkeypatch)
    domain._loaded = domain._loaded_key = None
    scene = write_scene(tmp_path / "scene.yaml", n)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        environment = domain.query_environment([str(scene), str(_request_file(tmp_path))])
        features = domain.features(environment)  # what every method's selection starts from
    assert len(environment.boxes) == n
    assert features.F.shape[0] == len(domain.action_ids()) and np.all(np.isfinite(features.X))
    assert counts.builds == [0]  # the robot alone, once
    assert counts.added <= robot.ADDED_SHAPES_MAX
    model = domain.scene_model(environment)
    assert counts.builds == [0, n] and counts.added <= robot.ADDED_SHAPES_MAX
    assert domain.scene_model(environment) is model and counts.builds == [0, n]  # kept


def _problem_scene(domain, scene_path: Path, request_path: Path):
    problem = read_problem(scene_path, request_path)
    return scene_of_problem(problem, "query", 0, domain._kin, domain.config.robot,
                            MoveItProblems().world_frames)


def test_the_check_model_answers_as_the_whole_scene(tmp_path, domain):
    """At configurations free and in collision, the model of the obstacles near the robot says
    what the model of all of them says: free or not, which bodies, how deep."""
    whole = _problem_scene(domain, write_scene(tmp_path / "scene.yaml", 150, seed=3, radius_m=(0.3, 1.1)),
                           _request_file(tmp_path))
    kin = domain._kin
    configurations = np.random.default_rng(1).uniform(kin.q_lower, kin.q_upper, size=(24, kin.n_joints))
    expected = [configuration_problem(kin, domain.scene_model(whole), q) for q in configurations]
    found = [configuration_problem(kin, check_model(domain, dataclasses.replace(whole, q_start=q, q_goal=q)), q)
             for q in configurations]
    assert found == expected
    assert 3 <= sum(e is not None for e in expected) <= 21  # both answers are met


def test_the_one_pass_model_is_the_added_shapes_model_bit_for_bit(tmp_path, domain, monkeypatch):
    """Distances, their gradients and the bodies of every pair near the robot, of a scene
    parsed with the robot and of the same scene added shape by shape to the robot-only model."""
    scene = _problem_scene(domain, write_scene(tmp_path / "scene.yaml", 40, seed=5, radius_m=(0.3, 1.1)),
                           _request_file(tmp_path))
    step = domain.config.dense_check_step_rad
    one_pass = robot.build_scene_model(obstacles_to_sdf(scene.boxes, visuals=False), step)
    added = robot.load_scene(robot.build_scene_model(None, step), scene.to_sdf())
    kin = domain._kin
    for q in np.random.default_rng(2).uniform(kin.q_lower, kin.q_upper, size=(30, kin.n_joints)):
        a, b = (m.checker.CalcRobotClearance(q, 0.3) for m in (one_pass, added))
        assert np.asarray(a.distances()).tobytes() == np.asarray(b.distances()).tobytes()
        assert np.asarray(a.jacobians()).tobytes() == np.asarray(b.jacobians()).tobytes()
        assert list(a.robot_indices()) == list(b.robot_indices())
        assert one_pass.checker.CheckConfigCollisionFree(q) == added.checker.CheckConfigCollisionFree(q)


POSE = "        - position: [1.2, 0.1, 0.3]\n          orientation: [0, 0, 0, 1]\n"
HOSTILE = {
    "huge_quaternion": (POSE.replace("[0, 0, 0, 1]", "[0, 0, 0, 1e200]"), "12:24",
                        "world.collision_objects.1.primitive_poses.0.orientation: a quaternion of norm 1e+200"),
    "tiny_quaternion": (POSE.replace("[0, 0, 0, 1]", "[0, 0, 0, 1e-12]"), "12:24",
                        "world.collision_objects.1.primitive_poses.0.orientation: a zero quaternion is no rotation"),
    "nan_quaternion": (POSE.replace("[0, 0, 0, 1]", "[0, .nan, 0, 1]"), "12:28",
                       "world.collision_objects.1.primitive_poses.0.orientation.1: must be a finite number; found nan"),
    "huge_position": (POSE.replace("[1.2,", "[1e300,"), "11:22",
                      "world.collision_objects.1.primitive_poses.0.position.0: must be within ±10000; found 1e+300"),
    "far_position": (POSE.replace("0.3]", "-10000.5]"), "11:32",
                     "world.collision_objects.1.primitive_poses.0.position.2: must be within ±10000; found -10000.5"),
    "huge_dimension": (POSE, "9:29", "world.collision_objects.1.primitives.0.dimensions.1: must be within ±10000; "
                       "found 1e+300"),
    "zero_dimension": (POSE, "9:29", "world.collision_objects.1.primitives.0.dimensions.1: must be positive; found 0.0"),
}


def _hostile_scene(case: str) -> str:
    pose, _, _ = HOSTILE[case]
    dimensions = {"huge_dimension": "[0.1, 1e300, 0.1]", "zero_dimension": "[0.1, 0, 0.1]"}.get(case, "[0.1, 0.1, 0.1]")
    return ("world:\n  collision_objects:\n"
            "    - id: fine\n      primitives: [{type: sphere, dimensions: [0.1]}]\n"
            "      primitive_poses: [{position: [1, 1, 1], orientation: [0, 0, 0, 1]}]\n"
            f"    - id: bad\n      primitives:\n        - type: box\n          dimensions: {dimensions}\n"
            f"      primitive_poses:\n{pose}")


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_value_is_one_located_line_and_no_warning(tmp_path, case):
    _, where, message = HOSTILE[case]
    scene = tmp_path / "scene.yaml"
    scene.write_text(_hostile_scene(case))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ProblemError, match=re.escape(f"{scene}:{where}: {message}")) as caught:
            read_problem(scene, _request_file(tmp_path))
    assert "\n" not in str(caught.value)


def test_a_hostile_joint_position_is_one_located_line(tmp_path):
    request = tmp_path / "request.yaml"
    request.write_text(_request(0.3).replace("position: 0.3", "position: 1e300", 1))
    scene = write_scene(tmp_path / "scene.yaml", 2)
    with pytest.raises(ProblemError, match=re.escape(
            f"{request}:9:19: goal_constraints.0.joint_constraints.0.position: must be within ±10000; found 1e+300")):
        read_problem(scene, request)


def test_a_scene_over_the_primitive_cap_is_refused_at_the_object_that_passes_it(tmp_path):
    primitives = ", ".join(["{type: 2, dimensions: [0.01]}"] * MAX_PRIMITIVES)
    poses = ", ".join(["{position: [1, 1, 1], orientation: [0, 0, 0, 1]}"] * MAX_PRIMITIVES)
    scene = tmp_path / "scene.yaml"
    scene.write_text("world:\n  collision_objects:\n"
                     f"    - {{id: full, primitives: [{primitives}], primitive_poses: [{poses}]}}\n"
                     "    - {id: one_more, primitives: [{type: 2, dimensions: [0.01]}],\n"
                     "       primitive_poses: [{position: [1, 1, 1], orientation: [0, 0, 0, 1]}]}\n")
    with pytest.raises(ProblemError, match=re.escape(
            f"{scene}:4:34: world.collision_objects.1.primitives: the scene holds more than "
            f"{MAX_PRIMITIVES} primitives, the most one scene may")) as caught:
        read_problem(scene, _request_file(tmp_path))
    assert "\n" not in str(caught.value)
    at_the_cap = tmp_path / "at_the_cap.yaml"  # the same without its last object: read
    at_the_cap.write_text(scene.read_text().split("    - {id: one_more")[0])
    assert len(read_problem(at_the_cap, _request_file(tmp_path)).obstacles) == MAX_PRIMITIVES


def test_the_command_line_selects_in_a_1000_primitive_scene_and_refuses_a_hostile_one(tmp_path):
    """A saved model lists its actions for a query of 1000 primitives; a quaternion of 1e200
    exits 2 with one line and no warning."""
    root = write_problems(tmp_path / "problems", n=3)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "toolbox.run", str(_scenario(tmp_path / "run.yaml", root, train=4)),
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    request = _request_file(tmp_path)
    plan = [sys.executable, "-W", "error", "-m", "toolbox.plan", str(out / "model")]
    big = write_scene(tmp_path / "big.yaml", 1000)
    done = subprocess.run(plan + [str(big), str(request), "--select-only"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    methods = json.loads((out / "model" / "manifest.json").read_text())["methods"]
    name, listed = done.stdout.strip().split(": ")
    assert name in {m["name"] for m in methods} and len(listed.split(", ")) == 2  # the run's N
    hostile = tmp_path / "hostile.yaml"
    hostile.write_text(_hostile_scene("huge_quaternion"))
    failed = subprocess.run(plan + [str(hostile), str(request), "--select-only"], capture_output=True, text=True, timeout=600)
    assert failed.returncode == 2 and failed.stdout == ""
    assert failed.stderr.count("\n") == 1 and failed.stderr.startswith(f"{hostile}:12:24: ")
    assert "Warning" not in failed.stderr


def test_the_certifier_keeps_no_scene_model_alive(tmp_path, domain):
    """A large scene's model is freed once its scene is done with, certified or not."""
    import gc
    import weakref

    from toolbox.manipulation.judge.certify import Certifier

    scene = _problem_scene(domain, write_scene(tmp_path / "scene.yaml", 80), _request_file(tmp_path))
    model = robot.build_scene_model(obstacles_to_sdf(scene.boxes, visuals=False), domain.config.dense_check_step_rad)
    Certifier(model, domain.config.certification)
    plant = weakref.ref(model.plant)
    del model
    gc.collect()
    assert plant() is None
