"""Every command's ``--help``: plain text (no docstring markup), an example, the exit statuses."""

import subprocess
import sys

import pytest

COMMANDS = ["toolbox.run", "toolbox.report", "toolbox.view", "toolbox.datasets", "toolbox.scenario",
            "toolbox.manipulation.library", "toolbox.manipulation.report.rerecording"]


@pytest.mark.parametrize("module", COMMANDS)
def test_help_has_an_example_and_the_exit_statuses(module):
    done = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert "examples:\n  python -m " in text and "exit status:\n  0" in text, text
    assert "``" not in text and ":func:" not in text and ":mod:" not in text, text


def test_plain_turns_markup_into_text():
    from toolbox.cli import plain

    assert plain("The ``run`` of :func:`~toolbox.pipeline.run` and :mod:`toolbox.scenario`.") == \
        "The run of toolbox.pipeline.run and toolbox.scenario."
