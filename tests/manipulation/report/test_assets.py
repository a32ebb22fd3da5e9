"""The arm's report assets: scene files, which episodes are recorded and why, and what a
recording's caption says."""

import numpy as np

from toolbox.domain import ReportContext
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.report.assets import episodes_to_record, report_assets

IDS = ("left_00", "left_01", "right_00", "right_01", "straight_line", "rrt_connect")
RESULTS = {"methods": {"learned": {"kind": "conseqopt_regressor"}, "fixed": {"kind": "static_greedy"}}}


def _context(tmp_path, success, lists, n_recordings=2, main_method="learned", environment=None,
             arrays=None, fixed=None) -> ReportContext:
    success = np.asarray(success, dtype=bool)
    cost = np.where(success, 1.0 + np.arange(success.shape[1]), 30.0)
    all_lists = {"learned": np.asarray(lists)}
    if fixed is not None:
        all_lists["fixed"] = np.asarray(fixed)
    return ReportContext(out_dir=tmp_path, action_ids=IDS, n_library=4,
                         outcomes={"test": {"cost": cost, "success": success}},
                         lists=all_lists, main_method=main_method,
                         n_recordings=n_recordings, environment=environment, arrays=arrays)


SUCCESS = [[1, 1, 1, 1, 1, 0],   # 0: everything succeeds
           [1, 0, 1, 0, 0, 0],   # 1: the straight line fails, both lists succeed
           [1, 0, 0, 0, 0, 0],   # 2: the straight line and the fixed list fail, the learned list succeeds
           [0, 0, 1, 1, 1, 0],   # 3: the learned list fails
           [0, 0, 0, 0, 0, 0]]   # 4: nothing succeeds
LEARNED = [[0, 1]] * 5
FIXED = [[2, 3]] * 5


def test_the_episodes_shown_are_the_cases_that_tell_the_story(tmp_path):
    context = _context(tmp_path, SUCCESS, LEARNED, n_recordings=5, fixed=FIXED)
    assert episodes_to_record(context, RESULTS) == [
        (1, "the straight line fails and learned succeeds"),
        (2, "the fixed list (fixed) fails and learned succeeds"),
        (3, "learned fails"), (0, ""), (4, "")]
    assert [i for i, _ in episodes_to_record(_context(tmp_path, SUCCESS, LEARNED, 2, fixed=FIXED), RESULTS)] == [1, 2]
    # without a fixed list in the results, the story is the straight line and a failure
    assert [i for i, _ in episodes_to_record(_context(tmp_path, SUCCESS, LEARNED, 3), {})] == [1, 3, 0]
    assert episodes_to_record(_context(tmp_path, SUCCESS, LEARNED, main_method=None)) == [(0, ""), (1, "")]


def test_when_the_fixed_list_never_fails_the_time_saved_and_the_slowest_scene_are_shown(tmp_path):
    success = [[1, 1, 1, 1, 1, 0],    # learned 1 s against fixed 3 s: saves 2 s
               [0, 1, 1, 1, 1, 0]]    # learned 2 s against fixed 3 s: saves 1 s, and its slowest scene
    context = _context(tmp_path, success, [[0, 1]] * 2, n_recordings=3, fixed=[[2, 3]] * 2)
    assert episodes_to_record(context, RESULTS) == [
        (0, "learned saves the most execution time over the fixed list (fixed)"),
        (1, "learned's slowest scene (it fails in none)")]


def test_scene_files_and_a_recording_of_the_best_chosen_seed(tmp_path, known_scene, small_config):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    seeds = domain.seeds(scene)
    trajectory = seeds.by_id("right_00").waypoints.astype(np.float32)
    straight = seeds.straight.waypoints.astype(np.float32)
    arrays = {"right_00": {"trajectory": trajectory}, "straight_line": {"trajectory": straight}}
    context = _context(tmp_path, [[0, 0, 1, 1, 0, 1]], [[3, 2]], n_recordings=1, fixed=[[0, 1]],
                       environment=lambda split, i: scene, arrays=lambda split, i: arrays)
    html, recording = report_assets(domain, context, RESULTS)
    assert (tmp_path / "scenes" / "test_000.sdf").read_text() == scene.to_sdf()
    assert html["kind"] == "html" and "Families: known 1." in html["html"]
    assert recording["path"] == "recordings/test_000.html"
    page = (tmp_path / recording["path"]).read_text()
    assert len(page) > 100_000
    # right_00 (cost 3) beats right_01 (cost 4) among the chosen seeds
    assert recording["caption"] == (
        "Seeds learned tried, in order: 1. right_01 succeeds, 4.00 s; 2. right_00 succeeds, 3.00 s. "
        "learned succeeds: the arm executes right_00, the fastest success of its list, in 3.00 s at 1 rad/s. "
        "Straight line (No Seed): collides after optimization. Fixed list (fixed): left_00, left_01: fails.")
    assert recording["title"] == "test scene 0 (known): the straight line fails and learned succeeds"
    assert "Shown because the straight line fails and learned succeeds." in page
    assert "slot 1: right_01 (succeeds)" in page and "straight line after optimization (collides)" in page

    no_recordings = _context(tmp_path, [[0, 0, 1, 1, 0, 1]], [[3, 2]], n_recordings=0,
                             environment=lambda split, i: scene)
    assert [a["kind"] for a in report_assets(domain, no_recordings, {})] == ["html"]
