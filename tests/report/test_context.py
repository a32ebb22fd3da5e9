"""The report's room-for-context and cross-validated-choice sections show results.json's numbers."""

from toolbox.report.context import headroom_section, selection_section


def _ci(values):
    return {"mean": values, "low": [v - 1 for v in values], "high": [v + 1 for v in values]}


RESULTS = {
    "report_wording": {"cost_label": "execution time", "cost_unit": "s"},
    "context_headroom": {
        "best fixed list": {"failures": _ci([85.0, 24.0, 4.0]), "best_cost": _ci([17.9, 7.24, 3.66])},
        "per-environment oracle": {"failures": _ci([0.0, 0.0, 0.0]), "best_cost": _ci([2.7, 2.7, 2.7])},
        "oracle_gain_percent": [84.9, 62.7, 26.3],
    },
    "methods": {
        "cv": {"selection": {"folds": 2, "chosen": "trees", "candidates": {
            "ridge": {"mean_value": 0.7, "per_fold": [0.69, 0.71]},
            "trees": {"mean_value": 0.9, "per_fold": [0.89, 0.91]}}}},
        "plain": {},
    },
}


def test_headroom_shows_every_list_first_and_last_slot_and_the_oracle_gain():
    page = headroom_section(RESULTS)
    assert "<th>failures at k = 1</th><th>execution time at k = 1</th>" in page
    assert "<th>failures at k = 3</th>" in page and "k = 2</th>" not in page
    assert "<td>best fixed list</td><td>85 <span class=ci>[84, 86]</span></td>" in page
    assert "84.9% at k = 1, 26.3% at k = 3" in page
    assert headroom_section({}) == ""


def test_selection_marks_the_chosen_candidate_with_its_fold_scores():
    page = selection_section(RESULTS)
    assert "<h3>cv</h3>" in page and "plain" not in page
    assert "<td>trees <b>(chosen)</b></td><td>0.9000</td><td>0.8900, 0.9100</td>" in page
    assert "<td>ridge</td><td>0.7000</td>" in page
    assert selection_section({"methods": {"plain": {}}}) == ""
