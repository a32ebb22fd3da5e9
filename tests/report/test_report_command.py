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
