"""The headline at every N, on hand-made results: the best learned list per k against the fixed
list, the room captured with its CI when the results carry it, from the means when they predate it."""

import pytest

from toolbox.report.per_n import per_n_headline, per_n_sentences, room_reason, room_text, shown_slots
from toolbox.report.terminal import terminal_summary


def _ci(values):
    return {"mean": list(values), "low": [v - 0.5 for v in values], "high": [v + 0.5 for v in values]}


def _method(kind, role, failures, cost):
    return {"kind": kind, "role": role, "slots": {"failures": _ci(failures), "best_cost": _ci(cost)}}


def _results(**extra):
    methods = {"learned A": _method("conseqopt_regressor", "learned", [5, 1], [9.0, 4.5]),
               "learned B": _method("conseqopt_classifier", "learned", [6, 0], [8.0, 4.0]),
               "fixed": _method("static_greedy", "baseline", [7, 2], [10.0, 5.0]),
               "oracle": _method("oracle", "oracle", [0, 0], [2.0, 2.0])}
    paired = {"fixed_list": "fixed", "methods": {
        "learned A": {"failures": {"mean": [-2, -1], "low": [-3, -2], "high": [-1, 0]},
                      "best_cost": {"mean": [-1.0, -0.5], "low": [-2.0, -0.9], "high": [0.1, -0.1]}},
        "learned B": {"failures": {"mean": [-1, -2], "low": [-3, -4], "high": [1, 0]},
                      "best_cost": {"mean": [-2.0, -1.0], "low": [-3.0, -1.5], "high": [-1.0, -0.4]}}}}
    headroom = {"per-environment oracle": {"best_cost": _ci([2.0, 2.0])}}
    return {"scenario": {"name": "toy"}, "sizes": {"slots": 2, "test": 30}, "methods": methods,
            "versus_fixed_list": paired, "context_headroom": headroom,
            "report_wording": {"cost_label": "execution time", "cost_unit": "s"}, **extra}


def test_every_n_has_its_best_learned_list_and_paired_verdicts():
    k1, k2 = per_n_headline(_results())
    assert (k1["k"], k1["best"], k2["k"], k2["best"]) == (1, "learned A", 2, "learned B")
    rows = {r["method"]: r for r in k1["rows"]}
    assert rows["learned A"]["failures_vs_fixed"]["verdict"] == "better"
    assert rows["learned B"]["best_cost_vs_fixed"]["verdict"] == "better"
    assert k1["beats"] == {"failures": 1, "best_cost": 1} and k2["beats"] == {"failures": 0, "best_cost": 2}
    assert k1["oracle_gain_percent"] == pytest.approx(80.0) and k2["oracle_gain_percent"] == pytest.approx(60.0)


def test_older_results_get_the_share_from_the_means():
    k1, _ = per_n_headline(_results())
    a1 = next(r for r in k1["rows"] if r["method"] == "learned A")["room"]
    assert a1 == {"mean": pytest.approx((10.0 - 9.0) / (10.0 - 2.0)), "estimated": True}
    assert room_text(a1) == "≈12%"


def test_stored_shares_carry_their_interval():
    stored = {"oracle_gain_percent": [80.0, 60.0], "methods": {
        "learned A": {"mean": [0.125, 0.2], "low": [0.05, 0.1], "high": [0.2, 0.3]},
        "learned B": {"mean": [0.25, None], "low": [0.1, None], "high": [0.4, None]}}}
    k1, k2 = per_n_headline(_results(room_captured=stored))
    b2 = next(r for r in k2["rows"] if r["method"] == "learned B")
    assert b2["room"] is None and room_text(None) == "–"
    b1 = next(r for r in k1["rows"] if r["method"] == "learned B")["room"]
    assert room_text(b1) == "25% [10, 40]"


def test_a_list_taking_little_room_is_explained_by_its_share_on_its_training_environments():
    test = {"oracle_gain_percent": [80.0, 60.0], "methods": {
        "learned A": {"mean": [0.125, 0.2], "low": [0.05, 0.1], "high": [0.2, 0.3]},
        "learned B": {"mean": [0.25, 0.7], "low": [-0.1, 0.55], "high": [0.4, 0.8]}}}
    train = {"oracle_gain_percent": [70.0, 50.0], "methods": {
        "learned A": {"mean": [0.9, 0.2], "low": [0.8, 0.1], "high": [1.0, 0.3]},
        "learned B": {"mean": [0.3, 0.8], "low": [0.2, 0.7], "high": [0.4, 0.9]}}}
    k1, k2 = per_n_headline(_results(room_captured=test, room_captured_train=train))
    rows = {(e["k"], r["method"]): (e, r) for e in (k1, k2) for r in e["rows"]}
    assert room_reason(*rows[1, "learned A"]) == ("on its training environments it takes 90%: it does "
                                                  "not carry over to new ones")
    assert room_reason(*rows[2, "learned A"]) == ("even on its training environments it takes only 20%: "
                                                  "its inputs do not tell them apart")
    assert room_reason(*rows[2, "learned B"]) is None  # 70% [55, 80] of the room: nothing to explain
    assert "training environments" not in " ".join(per_n_sentences(
        _results(room_captured=test)))  # results without the training share say nothing
    assert "captured (on its training environments it takes 90%: it does not carry over to new ones)." \
        in per_n_sentences(_results(room_captured=test, room_captured_train=train))[0]
    k1, _ = per_n_headline(_results(room_captured={**test, "oracle_gain_percent": [5.0, 60.0]},
                                    room_captured_train=train))
    assert all(room_reason(k1, r) is None for r in k1["rows"])  # little room: nothing to explain


def test_the_sentences_and_the_terminal_say_every_n():
    lines = per_n_sentences(_results())
    assert lines[0].startswith("N = 1: learned A (5 of 30 failed, mean execution time 9.00 s) against the "
                               "fixed list: failures -2 [-3, -1] (better)")
    assert "the oracle is 80.0% cheaper than the fixed list, ≈12% of that room captured" in lines[0]
    assert "0 of 2 learned lists beat the fixed list on failures" in lines[1]
    text = terminal_summary(_results())
    assert "at every N: the best learned list against the fixed list (paired, 95% CI)" in text
    assert "  N = 2: learned B" in text


@pytest.mark.parametrize("n, shown", [(1, [1]), (5, [1, 2, 3, 4, 5]), (7, [1, 2, 3, 5, 7]),
                                      (30, [1, 2, 3, 5, 10, 30])], ids=str)
def test_long_lists_show_a_few_lengths(n, shown):
    assert shown_slots(n) == shown


def test_without_a_fixed_list_there_is_no_per_n_headline():
    results = _results()
    del results["methods"]["fixed"], results["versus_fixed_list"]
    assert per_n_headline(results) == [] and per_n_sentences(results) == []
