"""The arm's report assets: scene files, which episodes are recorded, and a recording's caption."""

import numpy as np

from toolbox.domain import ReportContext
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.report_assets import episodes_to_record, report_assets

IDS = ("left_00", "left_01", "right_00", "right_01", "straight_line", "rrt_connect")


def _context(tmp_path, success, lists, n_recordings=2, main_method="learned", environment=None,
             arrays=None) -> ReportContext:
    success = np.asarray(success, dtype=bool)
    cost = np.where(success, 1.0 + np.arange(success.shape[1]), 30.0)
    return ReportContext(out_dir=tmp_path, action_ids=IDS, n_library=4,
                         outcomes={"test": {"cost": cost, "success": success}},
                         lists={"learned": np.asarray(lists)}, main_method=main_method,
                         n_recordings=n_recordings, environment=environment, arrays=arrays)


def test_episodes_where_the_method_beats_every_reference_come_first(tmp_path):
    success = [[1, 0, 0, 0, 1, 0],   # a reference succeeds
               [0, 0, 0, 0, 0, 0],   # nothing succeeds
               [0, 0, 1, 0, 0, 0],   # the method's list succeeds and both references fail
               [0, 1, 0, 0, 0, 0]]   # the library succeeds, but not in the method's list
    lists = [[0, 1], [0, 1], [2, 3], [2, 3]]
    assert episodes_to_record(_context(tmp_path, success, lists, n_recordings=3)) == [2, 0, 1]
    assert episodes_to_record(_context(tmp_path, success, lists, main_method=None)) == [0, 1]


def test_scene_files_and_a_recording_of_the_best_chosen_seed(tmp_path, known_scene, small_config):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    seeds = domain.seeds(scene)
    trajectory = seeds.by_id("right_00").waypoints.astype(np.float32)
    straight = seeds.straight.waypoints.astype(np.float32)
    arrays = {"right_00": {"trajectory": trajectory}, "straight_line": {"trajectory": straight}}
    context = _context(tmp_path, [[0, 0, 1, 1, 0, 1]], [[3, 2]], n_recordings=1,
                       environment=lambda split, i: scene, arrays=lambda split, i: arrays)
    html, recording = report_assets(domain, context, {})
    assert (tmp_path / "scenes" / "test_000.sdf").read_text() == scene.to_sdf()
    assert html["kind"] == "html" and "Families: known 1." in html["html"]
    assert recording["path"] == "recordings/test_000.html"
    assert (tmp_path / recording["path"]).stat().st_size > 100_000
    # right_00 (cost 3) beats right_01 (cost 4) among the chosen seeds
    assert recording["caption"] == ("straight line fails; learned chose right_01, right_00; "
                                    "animated: right_00 (3.00 s)")
    assert recording["title"] == "test scene 0 (known)"

    no_recordings = _context(tmp_path, [[0, 0, 1, 1, 0, 1]], [[3, 2]], n_recordings=0,
                             environment=lambda split, i: scene)
    assert [a["kind"] for a in report_assets(domain, no_recordings, {})] == ["html"]
