"""The headline of a run, on small hand-made results: the words and units a domain declares,
paired differences against the fixed list when the results carry them (and an honest fallback
when they do not), and the closed loop at every N."""

import re

import numpy as np
import pytest

from toolbox.report.plots import slot_figures
from toolbox.report.summary import closed_loop_headline, headline, offline_headline, verdict
from toolbox.report.terminal import terminal_summary
from toolbox.report.wording import cost_wording


def _ci(values):
    return {"mean": list(values), "low": [v - 0.5 for v in values], "high": [v + 0.5 for v in values]}


def _method(kind, role, failures, cost):
    return {"kind": kind, "role": role, "slots": {"failures": _ci(failures), "best_cost": _ci(cost),
                                                  "value": _ci([0.5, 0.6])},
            "gap_to_oracle": _ci([0.1, 0.0])}


def _results(**extra):
    methods = {"learned A": _method("conseqopt_regressor", "learned", [5, 1], [9.0, 4.5]),
               "learned B": _method("conseqopt_classifier", "learned", [6, 0], [8.0, 4.0]),
               "fixed": _method("static_greedy", "baseline", [7, 2], [10.0, 5.0]),
               "No Seed": _method("reference", "reference", [20, 20], [30.0, 30.0]),
               "oracle": _method("oracle", "oracle", [0, 0], [3.0, 3.0])}
    return {"scenario": {"name": "toy"}, "sizes": {"slots": 2, "test": 30}, "methods": methods, **extra}


PAIRED = {"fixed_list": "fixed", "methods": {
    "learned A": {"failures": {"mean": [-2, -1], "low": [-3, -2], "high": [-1, 0]}, "best_cost": {"mean": [-1.0, -0.5], "low": [-2.0, -0.9], "high": [0.1, -0.1]}},
    "learned B": {"failures": {"mean": [-1, -2], "low": [-3, -4], "high": [1, 0]},
                  "best_cost": {"mean": [-2.0, -1.0], "low": [-3.0, -1.5], "high": [-1.0, -0.4]}}}}
WORDING = {"cost_label": "execution time", "cost_unit": "s"}


def test_verdict_reads_the_interval_of_a_difference():
    assert verdict(-2.0, -0.1) == "better" and verdict(0.1, 2.0) == "worse"
    assert verdict(-1.0, 1.0) == "no measurable difference" == verdict(0.0, 0.0)
    assert verdict(-2.0, -0.1, lower_is_better=False) == "worse"


def test_the_domain_names_its_cost_and_unit_or_the_words_stay_neutral():
    assert cost_wording(_results())["axis"] == "mean best cost"
    declared = cost_wording(_results(report_wording=WORDING))
    assert declared == {"cost_label": "execution time", "cost_unit": "s", "axis": "mean execution time (s)"}
    figures = "".join(slot_figures(_results(report_wording=WORDING), {m: "#123456" for m in _results()["methods"]}))
    assert "Mean execution time (s) vs. slots" in figures and '"text":"mean execution time (s)"' in figures
    assert '"text":"failures (of 30)"' in figures


def test_offline_headline_pairs_every_method_with_the_fixed_list_at_n():
    h = offline_headline(_results(versus_fixed_list=PAIRED))
    assert h["fixed"] == "fixed" and h["paired"] and h["best"] == "learned B" and h["n"] == 2
    rows = {r["method"]: r for r in h["rows"]}
    assert [r["method"] for r in h["rows"]] == ["learned A", "learned B", "fixed", "No Seed", "oracle"]
    assert rows["learned B"]["best_cost"] == {"mean": 4.0, "low": 3.5, "high": 4.5}
    assert rows["learned B"]["best_cost_vs_fixed"] == {"mean": -1.0, "low": -1.5, "high": -0.4, "verdict": "better"}
    assert rows["learned B"]["failures_vs_fixed"]["verdict"] == "no measurable difference"
    assert rows["fixed"]["failures_vs_fixed"] is None and rows["oracle"]["best_cost_vs_fixed"] is None


def test_terminal_summary_says_n_units_and_the_paired_differences():
    text = terminal_summary(_results(versus_fixed_list=PAIRED, report_wording=WORDING))
    assert "toy: 30 test environments, lists of N = 2" in text
    assert ("At N = 2 (the first N actions of each list, 30 test environments), learned B, the best "
            "learned list: 0 failures, mean execution time 4.00 s; the best fixed list, fixed: 2 failures, "
            "mean execution time 5.00 s. Paired difference: failures -2 [-4, +0] (no measurable difference), "
            "execution time -1.00 s [-1.50, -0.40] (better)") in text
    assert ("0 of 2 learned lists beat the fixed list on failures with confidence; 2 of 2 learned "
            "lists beat the fixed list on execution time with confidence.") in text
    assert re.search(r"method +failures @N=2 +mean execution time \(s\) @N=2 +vs fixed", text)
    assert re.search(r"learned B +0 +4\.00 +failures -2 \[-4, \+0\]; execution time -1\.00 \[-1\.50, -0\.40\]", text)
    assert "failures@N" not in text and "best cost@N" not in text


def test_without_paired_differences_the_summary_says_so():
    text = terminal_summary(_results())
    assert "these results carry no paired differences" in text and "mean best cost 4.00;" in text
    assert "vs fixed" not in text


def _closed(costs: dict[str, list[float]], baseline="green_kelly"):
    names = list(costs)
    runs = [{"index": i, "results": {m: {"traversal_cost": costs[m][i], "success": costs[m][i] < 50}
                                     for m in names}} for i in range(len(costs[names[0]]))]
    summary = {"runs": len(runs), "baseline": baseline, "methods": {
        m: {"mean_cost": float(np.mean(c)), "low": float(np.min(c)), "high": float(np.max(c)),
            "success_rate": float(np.mean(np.array(c) < 50)),
            "vs_baseline": {"percent": 100 * (np.mean(c) / np.mean(costs[baseline]) - 1), "low": -60.0, "high": -10.0}}
        for m, c in costs.items()}}
    return {"runs": runs, "methods": names, "summary": summary}


def test_closed_loop_headline_at_every_n_against_the_baseline_and_the_fixed_list():
    costs = {"learned A": [10.0, 20.0, 30.0, 60.0], "fixed": [20.0, 20.0, 40.0, 60.0],
             "green_kelly": [40.0, 40.0, 40.0, 80.0]}
    info = {"baseline": "green_kelly", "metric": "traversal cost", "budget_label": "paths per step",
            "display_names": {"green_kelly": "Green–Kelly"}}
    results = _results(closed_loop={"5": _closed(costs), "10": _closed(costs)}, closed_loop_info=info)
    budgets = closed_loop_headline(results)
    assert [b["n"] for b in budgets] == [5, 10]
    rows = {r["method"]: r for r in budgets[0]["rows"]}
    assert rows["learned A"]["vs_fixed"]["percent"] == pytest.approx(100 * (120 / 140 - 1))
    assert rows["learned A"]["vs_fixed"]["low"] <= rows["learned A"]["vs_fixed"]["percent"]
    assert rows["fixed"]["vs_fixed"] is None and rows["green_kelly"]["label"] == "Green–Kelly"
    assert budgets[0]["best"] == "learned A"
    text = terminal_summary(results)
    assert "N = 5: learned A, the best learned list, has a mean traversal cost of 30.0 per run" in text
    assert "closed loop, N = 10 (paths per step), 4 runs" in text
    line = next(line for line in text.splitlines() if line.strip().startswith("learned A") and "%" in line)
    assert re.search(r"learned A +30\.0 +75\.0% +-40\.0% \[-60\.0, -10\.0\] +-14\.3% \[", line)
    gk = next(line for line in text.splitlines() if line.strip().startswith("Green–Kelly"))
    assert "baseline" in gk
    assert headline(results)["closed_loop_info"]["metric"] == "traversal cost"


def _grouped(n_groups):
    return {"fixed_list": "fixed", "methods": {"learned B": {
        "best_cost": {"mean": [-2.0, -1.0], "low": [-3.0, -1.5], "high": [-1.0, -0.4],
                      "groups_resampled": {"mean": [-2.0, -1.0], "low": [-4.0, -2.5], "high": [1.0, 0.3]}},
        "by_group": {f"family {g}": {"environments": 3} for g in range(n_groups)}}}}


def test_a_ci_that_resamples_whole_groups_is_reported_beside_the_paired_one():
    row = next(r for r in offline_headline(_results(versus_fixed_list=_grouped(10)))["rows"]
               if r["method"] == "learned B")
    assert row["best_cost_vs_fixed"]["groups"] == {"low": -2.5, "high": 0.3, "verdict": "no measurable difference"}
    text = terminal_summary(_results(versus_fixed_list=_grouped(10), report_wording=WORDING))
    assert "execution time -1.00 s [-1.50, -0.40] (resampling whole groups: [-2.50, +0.30]) (better)" in text


def test_over_fewer_than_ten_groups_no_group_resampled_interval_is_shown():
    row = next(r for r in offline_headline(_results(versus_fixed_list=_grouped(9)))["rows"]
               if r["method"] == "learned B")
    assert "groups" not in row["best_cost_vs_fixed"]
    assert "resampling whole groups" not in terminal_summary(_results(versus_fixed_list=_grouped(9)))
