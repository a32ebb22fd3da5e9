"""A run as a page of the manual: every number on it read from results.json."""

import json
import re
from pathlib import Path

import pytest

from toolbox.report.markdown import study_page

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.mark.parametrize("study", ["mbm_panda", "navigation_regimes"])
def test_every_method_row_shows_its_failures_and_cost(study):
    results = json.loads((REPORTS / study / "results.json").read_text(encoding="utf-8"))
    page = study_page(results, study, f"scenarios/{study}.yaml")
    assert page.startswith(f"# {study}\n")
    assert f"`python -m toolbox.run scenarios/{study}.yaml`" in page
    section = page.split("## Every method", 1)[1].split("\n## ", 1)[0]
    ks = [int(k) for k in re.search(r"k = ([\d /]+);", section)[1].split(" / ")]
    for name, method in results["methods"].items():
        row = next(line for line in section.splitlines() if line.startswith(f"| {name} |"))
        fails = row.split(" | ")[2]
        assert fails == " / ".join(f"{method['slots']['failures']['mean'][k - 1]:.0f}" for k in ks), row
    assert "## At every N" in page
    assert ("## Closed loop" in page) == bool(results.get("closed_loop"))


def test_a_renamed_study_is_titled_by_its_folder_and_says_what_it_was_run_as():
    results = json.loads((REPORTS / "mbm_panda" / "results.json").read_text(encoding="utf-8"))
    results["scenario"] = {**results["scenario"], "name": "old_name"}
    page = study_page(results, "new_name")
    assert page.startswith("# new_name\n")
    assert "Run as scenario `old_name`; the study has since been renamed `new_name`." in page


def test_a_pipe_in_a_name_does_not_break_the_table():
    results = json.loads((REPORTS / "mbm_panda" / "results.json").read_text(encoding="utf-8"))
    results["methods"] = {("a|b" if n == "random order" else n): m for n, m in results["methods"].items()}
    page = study_page(results, "x")
    assert "| a\\|b | baseline |" in page
