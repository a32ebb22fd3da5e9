"""``python -m toolbox.report DIR`` on folders that hold no usable results: one line, exit 2."""

import pytest

from toolbox.report.__main__ import main


@pytest.mark.parametrize("make, message", [
    (lambda d: None, "results.json: not found"),
    (lambda d: (d / "results.json").mkdir(), "cannot read results file: it is a directory, not a regular file"),
    (lambda d: (d / "results.json").write_bytes(b"\xff\xfe"), "not UTF-8 text (byte 0)"),
    (lambda d: (d / "results.json").write_text("{"), "results.json:1:2: not valid JSON"),
    (lambda d: (d / "results.json").write_text("[]"), "the top level is not an object"),
    (lambda d: (d / "results.json").write_text('{"scenario": {}, "methods": {}}'),
     "missing schema, sizes, action_ids, objective"),
    (lambda d: (d / "results.json").write_text(
        '{"schema": 1, "scenario": {}, "sizes": {}, "action_ids": [], "objective": {}, "methods": {}}'),
     "not a complete toolbox results file (KeyError"),
], ids=["missing", "folder", "not-utf8", "bad-json", "list", "missing-keys", "incomplete"])
def test_bad_results_are_one_line_and_exit_2(tmp_path, capsys, make, message):
    make(tmp_path)
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not (tmp_path / "index.html").exists()


def test_a_committed_report_re_rendered_says_so_and_keeps_its_numbers(tmp_path, capsys):
    import datetime
    import json
    import shutil
    from pathlib import Path

    # a study from before results carried the room captured: the page estimates it from the means
    source = Path(__file__).resolve().parents[2] / "reports" / "mbm_panda_data_library_chomp100" / "results.json"
    results = json.loads(source.read_text())
    assert "room_captured" not in results
    shutil.copy(source, tmp_path / "results.json")
    assert main([str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "index.html")
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    assert f"This page was re-rendered from the run's results.json on {today}" in page
    ran = datetime.datetime.fromisoformat(results["run_date"]).astimezone(datetime.timezone.utc)
    assert f"run {ran:%Y-%m-%d %H:%M} UTC" in page  # the run's own date stays
    assert "<h3>At every N</h3>" in page and "≈" in page
    assert (tmp_path / "results.json").read_bytes() == source.read_bytes()
