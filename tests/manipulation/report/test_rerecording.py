"""Making a finished report's recordings again: the scenes its results.json names, and the
scenario it ran, rebuilt from its settings with its files read from this checkout."""

import json
from pathlib import Path

from toolbox.manipulation.report.rerecording import recorded_scenes, run_scenario

ROOT = Path(__file__).resolve().parents[3]


def test_the_recorded_scenes_and_why_they_were_shown():
    results = {"assets": [
        {"kind": "html", "path": "recordings/test_001.html"},
        {"kind": "recording", "path": "recordings/test_005.html", "caption": "Seeds ...",
         "title": "test scene 5 (table_pick): the straight line fails and ours succeeds"},
        {"kind": "recording", "path": "recordings/test_012.html", "title": "test scene 12 (box)"}]}
    assert recorded_scenes(results) == [(5, "the straight line fails and ours succeeds", "Seeds ..."),
                                        (12, "", "")]


def test_the_scenario_of_a_committed_report_evaluates_as_its_run(tmp_path):
    from toolbox.evaluation import build_domain, evaluation_key

    results = json.loads((ROOT / "reports" / "manipulation_paper" / "results.json").read_text())
    elsewhere = tmp_path / "another_checkout"  # the files it named are read from this checkout
    ran_from = str(Path(results["scenario"]["path"]).parent.parent)
    moved = json.loads(json.dumps(results).replace(ran_from, str(elsewhere)))
    assert moved["scenario"]["path"] == str(elsewhere / "scenarios" / "manipulation_paper.yaml")
    scenario = run_scenario(moved, ROOT)
    assert evaluation_key(scenario, build_domain(scenario)) == results["evaluation"]["key"]
    assert [i for i, _, _ in recorded_scenes(results)] == [0, 18, 8]
