"""The rover's meshcat replays: the terrain mesh, one offline HTML file, several policies on
the same run with what each costed at every step, a camera that frames the whole run, the runs
chosen to show, and the live view of one state."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import external_references
from tests.report import meshcat_file
from toolbox.closed_loop import summarize_closed_loop
from toolbox.domain import ReportContext
from toolbox.navigation.domain import NavigationDomain
from toolbox.navigation.recording import (Drive, RoverRun, _FixedOrder, drive, ground_mesh, record_rover_run,
                                          serve_environment)
from toolbox.navigation.report_assets import compared, rover_recordings, runs_to_record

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


def test_rover_run_opens_offline_and_frames_every_rover_the_start_and_the_goal(tmp_path, domain):
    vertices, faces, colours = ground_mesh(domain.terrain("test", 0), max_vertices=16)
    fan = np.stack([np.column_stack([np.linspace(0, 2, 5), np.linspace(0, k, 5)]) for k in (-1, 0, 1)])
    one = np.array([[5.0, 5.0, 0.0], [6.0, 5.0, 0.1], [7.0, 5.5, 0.2]])
    two = np.array([[5.0, 5.0, 0.0], [5.0, 8.0, 1.5], [4.0, 12.0, 1.7]])
    drives = [Drive("one", (0.2, 0.6, 0.2, 1.0), one, [fan + one[0, :2], fan + one[1, :2]], [1, 2], "reaches"),
              Drive("two", (0.0, 0.0, 0.0, 1.0), two, [fan + two[0, :2], fan + two[1, :2]], [0, 0], "stuck")]
    run = RoverRun(vertices, faces, colours, drives, one[0], np.array([9.0, 6.0]), "Test run 0", ["why"])
    out = record_rover_run(run, tmp_path / "rover.html")
    page = out.read_text()
    assert len(page) > 100_000 and "<script" in page
    assert external_references(page) == []
    view = meshcat_file.camera(out)
    points = np.column_stack([np.vstack([one[:, :2], two[:, :2], [[9.0, 6.0]]]), np.zeros(7)])
    assert view.sees(points, aspect=4 / 3, margin=1.0).all()
    paths = [p for p, _, _ in meshcat_file.objects(out)]
    assert {"/drake/drives/0/rover", "/drake/drives/1/rover", "/drake/markers/goal", "/drake/markers/start"} <= set(paths)
    steps = meshcat_file.stepped_paths(out)
    assert [len(s["costed"]) for s in steps] == [2, 2]
    np.testing.assert_allclose(steps[1]["poses"], two, atol=1e-6)
    np.testing.assert_allclose(steps[0]["costed"][1], fan + one[1, :2], atol=2e-3)
    np.testing.assert_allclose(steps[0]["followed"][1], (fan + one[1, :2])[2], atol=2e-3)
    labels = {label["text"]: label for label in meshcat_file.labels(out)}
    assert labels["one"]["path"] == "drives/0/rover" and set(labels) == {"start", "goal", "one", "two"}
    assert "one: reaches" in page and "Test run 0" in page


def test_drive_records_what_each_policy_costed_at_every_step(domain):
    n_paths = domain.library.n_paths
    policies = {"reversed": lambda features, n: np.arange(n_paths)[::-1],
                "Green–Kelly": _FixedOrder(domain.green_kelly_order())}
    colours = {"reversed": (1.0, 0.0, 0.0, 1.0), "Green–Kelly": (0.0, 0.0, 0.0, 1.0)}
    run, drives = drive(domain, 1, policies, 6, colours)
    reference = domain.closed_loop("test", [1], {}, 6, builtins=("green_kelly",))["runs"][0]
    gk = drives[1]
    np.testing.assert_allclose(gk.poses[:, :2], reference["results"]["green_kelly"]["path_m"])
    assert gk.summary.startswith(f"reaches the goal in {reference['results']['green_kelly']['steps']} steps")
    assert len(gk.candidates) == len(gk.chosen) == len(gk.poses) - 1
    for paths, pose, best in zip(gk.candidates, gk.poses, gk.chosen):
        assert paths.shape == (6, domain.library.n_steps + 1, 2)
        np.testing.assert_allclose(paths[:, 0], np.tile(pose[:2], (6, 1)), atol=1e-9)
        assert 0 <= best < 6
    assert drives[0].label == "reversed" and run["index"] == 1


def _closed(domain, policies, budgets=(3, 6)):
    out = {}
    for n in budgets:
        runs = domain.closed_loop("test", [0, 1, 2, 3], policies, n, builtins=("green_kelly",))
        out[str(n)] = {**runs, "summary": summarize_closed_loop(runs, "green_kelly", resamples=200)}
    return out


def test_the_runs_shown_are_where_the_learned_list_wins_and_where_it_loses():
    def run(i, costs):
        return {"index": 10 + i, "results": {m: {"traversal_cost": c, "success": c < 100} for m, c in costs.items()}}

    closed = {"runs": [run(0, {"learned": 50, "fixed": 60, "green_kelly": 90}),     # beats GK by 40
                       run(1, {"learned": 20, "fixed": 80, "green_kelly": 40}),     # beats the fixed list by 60
                       run(2, {"learned": 300, "fixed": 60, "green_kelly": 30}),    # fails: loses by 270
                       run(3, {"learned": 150, "fixed": 60, "green_kelly": 900})]}  # fails: no win to show
    assert runs_to_record(closed, "learned", "fixed", 3) == [
        (10, "learned reaches the goal and gains the most on Green–Kelly"),
        (11, "learned reaches the goal and gains the most on the fixed list (fixed)"),
        (12, "learned loses the most to Green–Kelly")]
    assert runs_to_record(closed, "learned", None, 1) == [(10, "learned reaches the goal and gains the most on Green–Kelly")]


def test_rover_recordings_compare_the_best_learned_list_the_fixed_list_and_green_kelly(tmp_path, domain):
    n_paths = domain.library.n_paths
    ends = domain.library.headings_rad[:, -1]

    def towards_the_goal(features, n):  # the paths whose end heading is closest to the goal's bearing
        bearing = np.arctan2(features.X[-2], features.X[-3])
        return np.argsort(np.abs(np.angle(np.exp(1j * (ends - bearing)))), kind="stable")

    policies = {"learned": towards_the_goal, "worse": lambda features, n: np.arange(n_paths)[::-1],
                "fixed": lambda features, n: np.arange(n_paths)[::7]}
    closed = _closed(domain, policies)
    methods = {"worse": {"kind": "conseqopt_classifier", "role": "learned"},
               "learned": {"kind": "conseqopt_regressor", "role": "learned"},
               "fixed": {"kind": "static_greedy", "role": "baseline"}}
    results = {"methods": methods, "closed_loop": closed, "sizes": {"slots": 6},
               "closed_loop_info": domain.closed_loop_info}
    context = ReportContext(out_dir=tmp_path, action_ids=tuple(domain.action_ids()), n_library=n_paths,
                            outcomes={}, lists={}, main_method="worse", n_recordings=2, environment=None,
                            arrays=None, policies=policies)
    budget, learned, fixed = compared(context, results)
    gains = {b: closed[b]["summary"]["methods"]["learned"]["vs_baseline"]["percent"] for b in closed}
    assert learned == "learned" and fixed == "fixed" and budget == min(gains, key=gains.get)
    assets = rover_recordings(domain, context, results)
    expected = runs_to_record(closed[budget], "learned", "fixed", 2)
    assert [why for _, why in expected] == ["learned reaches the goal and gains the most on Green–Kelly",
                                            "learned reaches the goal and gains the most on the fixed list (fixed)"]
    assert [a["path"] for a in assets] == [f"recordings/rover_test_{i:03d}.html" for i, _ in expected]
    for asset, (index, why) in zip(assets, expected):
        assert asset["title"] == f"test run {index} at N = {budget}" + (f": {why}" if why else "")
        assert [k["label"] for k in asset["legend"]] == ["learned", "fixed", "Green–Kelly"]
        assert asset["legend"][2]["colour"] == "#000000"
        run = next(r for r in closed[budget]["runs"] if r["index"] == index)
        gk = run["results"]["green_kelly"]
        assert f"Green–Kelly {'reaches the goal in' if gk['success'] else ''}" in asset["caption"]
        assert f"traversal cost {gk['traversal_cost']:.1f}" in asset["caption"]
        rovers = [p for p, _, _ in meshcat_file.objects(tmp_path / asset["path"]) if p.endswith("/rover")]
        assert len(rovers) == 3
    no_policy = ReportContext(out_dir=tmp_path, action_ids=(), n_library=0, outcomes={}, lists={},
                              main_method="learned", n_recordings=1, environment=None, arrays=None)
    assert rover_recordings(domain, no_policy, {"sizes": {"slots": 6}}) == []


def test_serve_environment_shows_the_map_the_rover_and_its_library_live(domain, tmp_path):
    state = domain.environment("test", 0)
    handle = serve_environment(domain, state)
    assert handle.web_url().startswith("http://localhost:")
    (tmp_path / "live.html").write_text(handle.StaticHtml())
    drawn = {path: kind for path, kind, _ in meshcat_file.objects(tmp_path / "live.html")}
    assert {"/drake/terrain", "/drake/library", "/drake/cheapest", "/drake/rover", "/drake/markers/goal"} <= set(drawn)
    assert drawn["/drake/library"] == "LineSegments" and drawn["/drake/terrain"] == "Mesh"
    commands = meshcat_file.commands(tmp_path / "live.html")
    rover = next(c for c in commands if c.get("type") == "set_transform" and c["path"] == "/drake/rover")
    np.testing.assert_allclose(rover["matrix"][12:14], state.pose[:2])
