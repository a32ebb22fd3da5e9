"""Every closed-loop table shows each method's success rate (runs that reach the goal) beside
its cost, whatever the domain, and leaves the column out when the results carry none."""

import re

from toolbox.report.closed_loop import closed_loop_section
from toolbox.report.headline import closed_loop_table
from toolbox.report.summary import closed_loop_sentences

COSTS = {"learned": [10.0, 30.0, 90.0, 50.0], "fixed": [20.0, 30.0, 70.0, 90.0], "walker": [40.0, 40.0, 90.0, 90.0]}


def _results(with_success: bool = True) -> dict:
    runs = [{"results": {m: {"traversal_cost": c[i], "success": c[i] < 60} for m, c in COSTS.items()}}
            for i in range(4)]
    methods = {}
    for m, c in COSTS.items():
        methods[m] = {"mean_cost": sum(c) / 4, "low": min(c), "high": max(c),
                      "vs_baseline": {"percent": -10.0, "low": -20.0, "high": -1.0}}
        if with_success:
            methods[m]["success_rate"] = sum(x < 60 for x in c) / 4
    summary = {"runs": 4, "finished_by_all": 2, "baseline": "walker", "methods": methods}
    return {"scenario": {"name": "toy"}, "sizes": {"test": 4, "slots": 3},
            "methods": {"learned": {"kind": "conseqopt_regressor", "role": "learned", "slots": {}},
                        "fixed": {"kind": "static_greedy", "role": "baseline", "slots": {}}},
            "closed_loop": {"3": {"summary": summary, "runs": runs}},
            "closed_loop_info": {"baseline": "walker", "metric": "energy"}}


def _cells(page: str) -> dict[str, list[str]]:
    rows = re.findall(r"<tr[^>]*><td>(?:<span[^>]*></span>)?([^<]+)(?:<b>[^<]*</b>)?</td>(.*?)</tr>", page)
    return {name.strip(): re.findall(r"<td[^>]*>(.*?)</td>", cells) for name, cells in rows}


def test_the_headline_table_shows_success_beside_the_cost():
    page = closed_loop_table(_results(), {})
    assert "<th>mean energy<br>[95% CI]</th><th>success</th><th>vs walker</th>" in page
    cells = _cells(page)
    assert cells["learned"][1] == "75.0%" and cells["fixed"][1] == "50.0%" and cells["walker"][1] == "50.0%"
    assert cells["learned"][0].startswith("45.0")  # the cost stays first


def test_the_closed_loop_section_and_the_sentences_name_the_success_rate():
    page = closed_loop_section(_results(), {"learned": "#1f77b4", "fixed": "#ff7f0e"})
    assert "[95% CI]</th><th>success</th>" in page and _cells(page)["learned"][1] == "75.0%"
    assert "success 75.0%" in page  # the figure's hover text
    assert "(success in 75.0% of runs)" in closed_loop_sentences(_results())[0]


def test_results_without_a_success_rate_leave_the_column_out():
    results = _results(with_success=False)
    assert "<th>success</th>" not in closed_loop_table(results, {})
    assert "<th>success</th>" not in closed_loop_section(results, {})
    assert "success in" not in closed_loop_sentences(results)[0]
    assert len(_cells(closed_loop_table(_results(), {}))["learned"]) == len(_cells(closed_loop_table(results, {}))["learned"]) + 1
