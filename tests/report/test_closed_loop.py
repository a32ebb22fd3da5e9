"""The closed-loop section takes its words from the domain (``closed_loop_info``), and renders
results written without them in neutral words."""

import re

from toolbox.report.closed_loop import closed_loop_info, closed_loop_section


def _summary(methods: list[str], baseline: str) -> dict:
    entry = {"mean_cost": 10.0, "low": 9.0, "high": 11.0, "success_rate": 0.5,
             "mean_cost_finished_by_all": 8.0,
             "vs_baseline": {"percent": -12.5, "low": -20.0, "high": -5.0}}
    return {"runs": 4, "finished_by_all": 2, "baseline": baseline,
            "methods": {m: dict(entry) for m in methods}}


def _results(info: dict | None) -> dict:
    methods = ["learned", "walk_straight", "everything"]
    results = {"closed_loop": {str(n): {"summary": _summary(methods, "walk_straight")} for n in (3, 9)}}
    if info is not None:
        results["closed_loop_info"] = info
    return results


INFO = {"baseline": "walk_straight", "metric": "energy used", "budget_label": "moves tried per step",
        "runs": "mazes never seen in training",
        "display_names": {"walk_straight": "Straight walker", "everything": "try everything"},
        "colours": {"everything": "#123456"}, "dotted": ["everything"]}


def test_the_words_and_names_come_from_the_info():
    page = closed_loop_section(_results(INFO), {"learned": "#1f77b4"})
    assert "mean energy used against the baseline" in page
    assert "Mean energy used vs. N" in page and "N (moves tried per step)" in page
    assert "the same runs (mazes never seen in training)" in page
    assert page.count("<th>vs Straight walker</th>") == 2
    assert re.findall(r"<tr><td>([^<]+)</td>", page) == ["learned", "Straight walker", "try everything"] * 2
    assert '"color":"#123456","dash":"dot"' in page  # colour and dots of a built-in, from the info
    assert '"color":"#000000","dash":"solid"' in page  # the baseline without a colour: black
    assert '"color":"#1f77b4","dash":"solid"' in page  # a method keeps its colour of the report
    assert "-12.5% [-20.0, -5.0]" in page


def test_results_without_info_render_in_neutral_words():
    page = closed_loop_section(_results(None), {})
    assert "mean cost against the baseline" in page and "N (actions per step)" in page
    assert page.count("<th>vs walk_straight</th>") == 2
    assert closed_loop_info(_results(None))["baseline"] == "walk_straight"
    assert closed_loop_section({"closed_loop": {}}, {}) == ""



def test_tables_compare_with_the_fixed_list_paired_over_runs_and_name_the_baseline():
    costs = {"learned": [10.0, 30.0, 50.0], "fixed": [20.0, 30.0, 70.0], "walk_straight": [40.0, 40.0, 40.0]}
    runs = [{"results": {m: {"traversal_cost": c[i]} for m, c in costs.items()}} for i in range(3)]
    summary = _summary(list(costs), "walk_straight")
    results = {"methods": {"learned": {"kind": "conseqopt_regressor", "role": "learned"},
                           "fixed": {"kind": "static_greedy", "role": "baseline"}},
               "closed_loop": {"3": {"summary": summary, "runs": runs}}, "closed_loop_info": INFO}
    page = closed_loop_section(results, {"learned": "#1f77b4", "fixed": "#ff7f0e"})
    assert "<th>vs fixed</th>" in page
    cells = dict(re.findall(r"<tr><td>([^<]+)</td>(.*?)</tr>", page))
    assert f"{100 * (90 / 120 - 1):+.1f}% [" in cells["learned"]  # paired: mean 30 against 40
    assert "<td>fixed list</td>" in cells["fixed"] and cells["Straight walker"].count("<td>baseline</td>") == 2
