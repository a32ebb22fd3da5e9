"""The rover's meshcat replay: the terrain mesh, one offline HTML file, the followed paths."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import external_references
from toolbox.domain import ReportContext
from toolbox.navigation.domain import NavigationDomain
from toolbox.navigation.recording import RoverRun, ground_mesh, record_rover_run, rover_recording

from .helpers import small_config


@pytest.fixture(scope="module")
def domain():
    return NavigationDomain(small_config(), random_seed=11)


def test_ground_mesh_covers_the_map_with_its_colours(domain):
    terrain = domain.terrain("test", 0)
    vertices, faces, colours = ground_mesh(terrain, max_vertices=16)
    step = int(np.ceil(max(terrain.shape) / 16))
    h, w = -(-terrain.shape[0] // step), -(-terrain.shape[1] // step)
    assert vertices.shape == colours.shape == (3, h * w)
    assert faces.shape == (3, 2 * (h - 1) * (w - 1)) and faces.min() == 0 and faces.max() == h * w - 1
    assert np.all(vertices[2] == 0) and 0.0 <= colours.min() and colours.max() <= 1.0
    np.testing.assert_allclose(vertices[:2, 0], terrain.centre_of(0, 0))
    np.testing.assert_allclose(colours[:, 1], terrain.overhead_rgb[0, step] / 255.0)


def test_rover_run_opens_offline(tmp_path, domain):
    vertices, faces, colours = ground_mesh(domain.terrain("test", 0), max_vertices=16)
    poses = np.array([[5.0, 5.0, 0.0], [6.0, 5.0, 0.1], [7.0, 5.5, 0.2]])
    fan = np.stack([np.column_stack([np.linspace(0, 2, 5), np.linspace(0, k, 5)]) for k in (-1, 0, 1)])
    run = RoverRun(vertices, faces, colours, poses, [fan + poses[0, :2], fan + poses[1, :2]], [1, 2],
                   poses[:, :2], np.array([9.0, 6.0]))
    page = record_rover_run(run, tmp_path / "rover.html").read_text()
    assert len(page) > 100_000 and "<script" in page
    assert external_references(page) == []


def test_rover_recording_replays_test_run_0_of_the_main_method(tmp_path, domain):
    n_paths = domain.library.n_paths
    policy = lambda features, n: np.arange(n_paths)[::-1]  # noqa: E731
    context = ReportContext(out_dir=tmp_path, action_ids=tuple(domain.action_ids()), n_library=n_paths,
                            outcomes={}, lists={}, main_method="reversed", n_recordings=1,
                            environment=None, arrays=None, policies={"reversed": policy})
    (asset,) = rover_recording(domain, context, n_slots=6)
    drive = domain.closed_loop("test", [0], {"reversed": policy}, 6, builtins=())["runs"][0]
    result = drive["results"]["reversed"]
    assert asset["path"] == "recordings/rover_test_000.html"
    assert (tmp_path / asset["path"]).stat().st_size > 100_000
    assert asset["title"] == "test run 0 with reversed at N = 6"
    assert asset["caption"].startswith(f"{result['steps']} steps, {result['status']}, traversal cost "
                                       f"{result['traversal_cost']:.1f}: ")
    no_policy = ReportContext(out_dir=tmp_path, action_ids=(), n_library=0, outcomes={}, lists={},
                              main_method="reversed", n_recordings=1, environment=None, arrays=None)
    assert rover_recording(domain, no_policy, n_slots=6) == []
