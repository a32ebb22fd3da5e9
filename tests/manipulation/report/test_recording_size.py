"""A recording a newcomer can open: at most 3 MB on the shipped arm and on the MotionBenchMaker
Panda (whose visual meshes alone are 9 MB), the arm in colour (not black), the hand's start and
goal marked by spheres at the ends of its straight-line path, and the walls between the camera
and the hand see-through."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tests.report import meshcat_file
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.report.recording import (
    GOAL,
    SEE_THROUGH,
    START,
    Episode,
    must_see,
    record_episode,
    sight_blocked,
)
from toolbox.manipulation.scene.obstacles import Box, obstacles_to_sdf

MAX_BYTES = 3_000_000
SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"


def _episode(domain, scene) -> Episode:
    """The scene with its library, five chosen seeds and the first one executed."""
    seeds = domain.seeds(scene)
    chosen = seeds.library[:5]
    trajectory = chosen[0].waypoints
    return Episode(
        scene_sdf=scene.to_sdf(), boxes=scene.boxes,
        library_paths=[domain.tool_path(s.waypoints) for s in seeds.library],
        straight_path=domain.tool_path(seeds.straight.waypoints),
        chosen_paths=[domain.tool_path(s.waypoints) for s in chosen],
        chosen_labels=[s.action_id for s in chosen], trajectory=trajectory,
        failed_path=domain.tool_path(seeds.straight.waypoints),
        executed_path=domain.tool_path(trajectory), max_speed_rad_s=domain.config.max_speed_rad_s,
        title="episode", caption=["a caption"], robot=domain.config.robot)


def _check(out: Path, episode: Episode, robot_model: str) -> list[int]:
    """Check the file's size and markers; the brightest channel of each part of the arm,
    which has a colour of its own (meshcat draws a mesh whose texture is missing black)."""
    assert out.stat().st_size <= MAX_BYTES
    objects = meshcat_file.objects(out)
    arm = [colour for path, _, colour in objects if path.startswith(f"/drake/scene/{robot_model}/")]
    assert arm and None not in arm and 0 not in arm
    colours = {path: colour for path, _, colour in objects}
    assert colours["/drake/markers/start"] == meshcat_file.hex_colour(START)
    assert colours["/drake/markers/goal"] == meshcat_file.hex_colour(GOAL)
    placed = {c["path"]: np.array(c["matrix"][12:15]) for c in meshcat_file.commands(out)
              if c.get("type") == "set_transform" and c["path"].startswith("/drake/markers/")}
    np.testing.assert_allclose(placed["/drake/markers/start"], episode.straight_path[0], atol=1e-9)
    np.testing.assert_allclose(placed["/drake/markers/goal"], episode.straight_path[-1], atol=1e-9)
    assert {"start", "goal"} <= {label["text"] for label in meshcat_file.labels(out)}
    return [max(colour >> 16, (colour >> 8) & 255, colour & 255) for colour in arm]


def test_a_recording_of_the_shipped_arm_is_small_in_colour_and_marked(known_scene, small_config, tmp_path):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    episode = _episode(domain, scene)
    brightness = _check(record_episode(episode, tmp_path / "rec.html"), episode, "toolbox_iiwa14")
    assert max(brightness) == 255  # its orange links (its gripper is dark grey)


def test_a_recording_of_the_motionbenchmaker_panda_is_small_in_colour_and_marked(tmp_path):
    from toolbox.datasets import DatasetNotFound, dataset_path
    from toolbox.evaluation import build_domain
    from toolbox.scenario.loading import load_scenario

    try:
        dataset_path("motionbenchmaker")
    except DatasetNotFound:
        pytest.skip("needs the MotionBenchMaker dataset: python -m toolbox.datasets fetch motionbenchmaker")
    domain = build_domain(load_scenario(SCENARIOS / "mbm_panda.yaml"))
    scene = domain.environment("test", 4, None)  # a cage: the hand goes in
    episode = _episode(domain, scene)
    brightness = _check(record_episode(episode, tmp_path / "rec.html"), episode, "panda")
    assert min(brightness) >= 200  # the model's white, every link


def test_walls_around_the_hand_are_drawn_see_through(known_scene, small_config, tmp_path):
    """The hand's goal inside a closed cage: every wall between the file's camera and a point
    of the hand's path is translucent in the file; the others are not."""
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    goal = domain.tool_path(domain.seeds(scene).straight.waypoints)[-1]
    half, t = 0.15, 0.01
    walls = [Box(f"wall_{axis}{side:+d}", tuple(goal + side * half * np.eye(3)[axis]),
                 tuple(np.where(np.eye(3)[axis] > 0, t, 2 * half)))
             for axis in range(3) for side in (-1, 1)]
    boxes = (*[b for b in scene.boxes if b.name == "table"], *walls)
    episode = dataclasses.replace(_episode(domain, scene), boxes=boxes,
                                  scene_sdf=obstacles_to_sdf(boxes, model_name="scene_test_0"))
    out = record_episode(episode, tmp_path / "cage.html")
    view = meshcat_file.camera(out)
    opacity = {c["path"].rsplit("/", 1)[1]: c["value"] for c in meshcat_file.commands(out)
               if c.get("property") == "modulated_opacity" and "/obstacles/" in c["path"]}
    blocking = {w.name for w in walls if sight_blocked(view.position, must_see(episode, samples=40), [w]).any()}
    assert blocking and {w.name for w in walls if opacity[w.name] == SEE_THROUGH} == blocking
