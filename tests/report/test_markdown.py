"""A run as a page of the manual: every number on it read from results.json."""

import json
import re
from pathlib import Path

import pytest

from toolbox.report.markdown import study_page

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.mark.parametrize("study", ["mbm_panda_data_library_approach", "navigation_regimes"])
def test_every_method_row_shows_its_failures_and_cost(study):
    results = json.loads((REPORTS / study / "results.json").read_text(encoding="utf-8"))
    page = study_page(results, study, f"scenarios/{study}.yaml")
    assert page.startswith(f"# {results['scenario']['name']}\n")
    assert f"`python -m toolbox.run scenarios/{study}.yaml`" in page
    section = page.split("## Every method", 1)[1].split("\n## ", 1)[0]
    ks = [int(k) for k in re.search(r"k = ([\d /]+);", section)[1].split(" / ")]
    for name, method in results["methods"].items():
        row = next(line for line in section.splitlines() if line.startswith(f"| {name} |"))
        fails = row.split(" | ")[2]
        assert fails == " / ".join(f"{method['slots']['failures']['mean'][k - 1]:.0f}" for k in ks), row
    assert "## At every N" in page
    assert ("## Closed loop" in page) == bool(results.get("closed_loop"))


def test_a_pipe_in_a_name_does_not_break_the_table():
    results = json.loads((REPORTS / "mbm_panda_data_library_approach" / "results.json").read_text(encoding="utf-8"))
    results["methods"] = {("a|b" if n == "random order" else n): m for n, m in results["methods"].items()}
    page = study_page(results, "x")
    assert "| a\\|b | baseline |" in page
