"""Recordings of the arm are one self-contained HTML file that opens offline; the live view
serves one scene on localhost."""

import numpy as np
import pytest

from tests.conftest import external_references
from toolbox.manipulation.boxes import Box
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.recording import Episode, _timed, record_episode, serve_environment
from toolbox.manipulation.robot import boxes_to_sdf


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


def test_serve_environment_shows_the_scene_live(known_scene, small_config):
    scene, _ = known_scene
    handle = serve_environment(ManipulationDomain(small_config, random_seed=0), scene)
    assert handle.web_url().startswith("http://localhost:")
    with pytest.raises(AttributeError):
        handle.nonexistent_method  # the handle is the live Meshcat itself, not a copy
