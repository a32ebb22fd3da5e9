"""Recordings of the arm: one self-contained HTML file that opens offline, with a camera that
sees the arm, the target and the hand past the obstacles, the chosen seeds drawn over the
library in their own colours, a caption and a legend; the live view serves one scene."""

import numpy as np
import pytest

from tests.conftest import external_references
from tests.report import meshcat_file
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.report.recording import (
    EXECUTED,
    LIBRARY,
    SLOTS,
    STRAIGHT,
    TARGET,
    Episode,
    _timed,
    record_episode,
    serve_environment,
    sight_blocked,
)
from toolbox.manipulation.scene.obstacles import Box
from toolbox.manipulation.scene.obstacles import obstacles_to_sdf as boxes_to_sdf


def test_recording_opens_offline(tmp_path):
    sdf = boxes_to_sdf([Box("table", (0.7, 0.0, -0.025), (0.8, 1.2, 0.05)),
                        Box("block", (0.6, 0.2, 0.1), (0.1, 0.1, 0.2))])
    q0, q1 = np.zeros(7), np.array([0.5, 0.3, 0.0, -1.0, 0.0, 0.8, 0.0])
    trajectory = np.linspace(q0, q1, 20)
    path = np.column_stack([np.linspace(0.3, 0.6, 20), np.zeros(20), np.linspace(0.8, 0.3, 20)])
    episode = Episode(scene_sdf=sdf, library_paths=[path, path + 0.05], straight_path=path,
                      chosen_paths=[path + 0.05], trajectory=trajectory, failed_path=path - 0.05,
                      max_speed_rad_s=0.1)
    out = record_episode(episode, tmp_path / "rec.html")
    html = out.read_text()
    assert len(html) > 100_000 and "<script" in html
    assert not external_references(html)
    assert "<link" not in html.split("<script", 1)[0]
    # the animation (10 s at 30 frames per second) is part of the file
    still = record_episode(Episode(sdf, [path], path, [], None), tmp_path / "still.html")
    assert len(html) > len(still.read_text()) + 50_000


def test_animation_is_timed_at_the_speed_limit():
    trajectory = np.array([[0.0] * 7, [1.0] + [0.0] * 6, [1.0, 0.5] + [0.0] * 5])
    times, q = _timed(trajectory, max_speed_rad_s=1.0, fps=10)
    assert np.isclose(times[-1], 1.5)
    np.testing.assert_allclose(q[-1], trajectory[-1])
    np.testing.assert_allclose(q[np.isclose(times, 1.0)][0], trajectory[1])
    times, q = _timed(np.zeros((4, 7)), max_speed_rad_s=1.0)
    assert times.tolist() == [0.0] and q.shape == (1, 7)


def test_a_line_of_sight_is_blocked_only_by_a_box_it_crosses():
    wall = Box("wall", (1.0, 0.0, 0.5), (0.1, 1.0, 1.0), yaw_rad=0.3)
    camera = np.array([2.0, 0.0, 0.5])
    points = np.array([[0.0, 0.0, 0.5],     # behind the wall
                       [0.0, 3.0, 0.5],     # beside it
                       [1.5, 0.0, 0.5],     # in front of it
                       [0.0, 0.0, 2.5]])    # over it
    np.testing.assert_array_equal(sight_blocked(camera, points, [wall]), [True, False, False, False])
    surface = np.array([[1.0 + 0.05 / np.cos(0.3), 0.0, 0.5]])  # on the wall's near face
    assert not sight_blocked(camera, surface, [wall]).any()
    assert not sight_blocked(camera, points, []).any()


@pytest.fixture(scope="module")
def walled(known_scene, small_config, tmp_path_factory):
    """The known scene with a tall wall behind the target (it hides the target from a camera
    on the far side of the table), recorded with two chosen seeds; (out, episode, boxes)."""
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    seeds = domain.seeds(scene)
    boxes = (*scene.boxes, Box("wall", (0.95, 0.0, 0.6), (0.05, 1.6, 1.2)))
    trajectory = seeds.by_id("right_00").waypoints
    episode = Episode(
        scene_sdf=boxes_to_sdf(boxes, model_name="scene_test_0"), boxes=boxes,
        library_paths=[domain.tool_path(s.waypoints) for s in seeds.library],
        straight_path=domain.tool_path(seeds.straight.waypoints),
        chosen_paths=[domain.tool_path(seeds.by_id(a).waypoints) for a in ("left_01", "right_00")],
        chosen_labels=["left_01 (collides)", "right_00 (succeeds)"], trajectory=trajectory,
        executed_path=domain.tool_path(trajectory), title="Test scene 0 (known): learned",
        caption=["Seeds learned tried, in order: 1. left_01 collides; 2. right_00 succeeds, 3.10 s."])
    out = record_episode(episode, tmp_path_factory.mktemp("walled") / "rec.html")
    return out, episode, boxes


def test_the_camera_sees_the_arm_the_target_and_the_hand_past_the_obstacles(walled, kin):
    out, episode, boxes = walled
    view = meshcat_file.camera(out)
    q = np.asarray(episode.trajectory)
    q = q[[0, len(q) // 2, -1]]
    links = kin.link_poses(q)[:, :, :3, 3].reshape(-1, 3)
    hand = kin.tool_positions(q)
    target = next(b for b in boxes if b.name == "target")
    top = np.array(target.center_m) + [0.0, 0.0, target.size_m[2] / 2]
    # every link of the arm, the hand and the target project inside a 4:3 window
    assert view.sees(np.vstack([links, hand, top]), aspect=4 / 3, margin=1.0).all()
    obstacles = [b for b in boxes if b.name != "target"]
    assert not sight_blocked(view.position, np.vstack([hand, top]), obstacles).any()
    # a fixed camera on the far side of the table would look at the wall instead
    assert sight_blocked(np.array([1.9, -1.5, 1.4]), top[None], obstacles).all()


def test_chosen_seeds_are_drawn_after_the_library_thicker_and_in_their_own_colours(walled):
    out, episode, _ = walled
    objects = meshcat_file.objects(out)
    order = {path: i for i, (path, _, _) in enumerate(objects)}
    library = [p for p in order if "/routes/1_library/" in p]
    chosen = [p for p in order if "/routes/4_chosen/" in p]
    assert len(library) == len(episode.library_paths) and chosen == ["/drake/routes/4_chosen/slot_1",
                                                                     "/drake/routes/4_chosen/slot_2"]
    assert max(order[p] for p in library) < min(order[p] for p in chosen)
    kinds = {path: kind for path, kind, _ in objects}
    colours = {path: colour for path, _, colour in objects}
    assert {kinds[p] for p in library} == {"Line"} and {kinds[p] for p in chosen} == {"Mesh"}  # tubes
    assert [colours[p] for p in chosen] == [meshcat_file.hex_colour(c) for c in SLOTS[:2]]
    target = next(c for p, _, c in objects if p.endswith("/target"))
    others = {meshcat_file.hex_colour(c) for c in (LIBRARY, STRAIGHT, EXECUTED)} | {target}
    assert len({colours[p] for p in chosen} | others) == len(chosen) + len(others)
    assert target == meshcat_file.hex_colour(TARGET)
    assert colours["/drake/routes/5_executed"] == meshcat_file.hex_colour(EXECUTED)
    # numbered by slot on the page, with a caption and a legend
    assert [label["text"] for label in meshcat_file.labels(out)] == ["1", "2", "start", "goal", "target"]
    page = out.read_text()
    for text in ("Test scene 0 (known): learned", "slot 1: left_01 (collides)", "slot 2: right_00 (succeeds)",
                 "executed (optimized) trajectory", "Seeds learned tried, in order"):
        assert text in page


def test_serve_environment_shows_the_scene_live(known_scene, small_config):
    scene, _ = known_scene
    handle = serve_environment(ManipulationDomain(small_config, random_seed=0), scene)
    assert handle.web_url().startswith("http://localhost:")
    with pytest.raises(AttributeError):
        handle.nonexistent_method  # the handle is the live Meshcat itself, not a copy
