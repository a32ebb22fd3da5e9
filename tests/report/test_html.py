"""The HTML report of a real (small) synthetic run: self-contained, one row per method in every
table, and the numbers on the page are the numbers in the results."""

import html
import json
import os
import re
from decimal import Decimal
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT, external_references
from toolbox.report.summary import number
from toolbox import pipeline
from toolbox.report import render, write_report
from toolbox.scenario import load_scenario

#: a method name that must be escaped on the page
ODD_NAME = "static <greedy> & co"
COLUMNS = {"Failures": "failures", "Mean best cost": "best_cost", "Objective f": "value",
           "Regret at slot k": "regret", "Cost with fallback": "cost_with_fallback",
           "gap to oracle (f)": "gap_to_oracle"}
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    scenario = load_scenario(ROOT / "scenarios" / "quickstart_synthetic.yaml")
    methods = [m.model_copy(update={"name": ODD_NAME}) if m.kind == "static_greedy" else m
               for m in scenario.methods]
    small = scenario.model_copy(update={
        "train": 80, "test": 40, "methods": methods,
        "report": scenario.report.model_copy(update={"bootstrap_resamples": 200})})
    out = tmp_path_factory.mktemp("report")
    results = pipeline.run(small, out, workers=1)
    page = write_report(out, results).read_text(encoding="utf-8")
    return results, out, page


class _Page(HTMLParser):
    """Tables (under their last heading) as rows of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables: list[tuple[str, list[list[str]]]] = []
        self.heading, self._text, self._cell = "", None, None

    def handle_starttag(self, tag, attrs):
        if tag in ("h2", "h3"):
            self._text = []
        elif tag == "table":
            self.tables.append((self.heading, []))
        elif tag == "tr":
            self.tables[-1][1].append([])
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "br" and self._cell is not None:
            self._cell.append(" ")

    def handle_endtag(self, tag):
        if tag in ("h2", "h3") and self._text is not None:
            self.heading, self._text = "".join(self._text).strip(), None
        elif tag in ("td", "th") and self._cell is not None:
            self.tables[-1][1][-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        for sink in (self._text, self._cell):
            if sink is not None:
                sink.append(data)


def _parse(page: str) -> _Page:
    parsed = _Page()
    parsed.feed(page)
    return parsed


def _figures(page: str) -> list[tuple[list, dict]]:
    """(traces, layout) of every plotly figure on the page."""
    decoder, out = json.JSONDecoder(), []
    for match in re.finditer(r'Plotly\.newPlot\(\s*"[^"]+",\s*', page):
        traces, end = decoder.raw_decode(page, match.end())
        layout, _ = decoder.raw_decode(page, page.index("{", end))
        out.append((traces, layout))
    return out


def _shows(text: str, value: float) -> bool:
    """``text`` is ``value`` rounded to the digits it shows (``12.3``, ``1.23e+03``, ``45.0%``)."""
    percent = text.endswith("%")
    shown = Decimal(text.rstrip("%"))
    if percent:
        value = 100 * value
    return abs(float(shown) - value) <= 0.5 * 10.0 ** shown.as_tuple().exponent + 1e-12


def _interval(cell: str) -> tuple[str, str, str]:
    match = re.fullmatch(rf"({NUMBER}) \[({NUMBER}), ({NUMBER})\]", cell)
    assert match, f"not 'mean [low, high]': {cell!r}"
    return match.groups()


def test_report_is_one_self_contained_file(run):
    _, out, page = run
    assert page.startswith("<!DOCTYPE html>") and page.endswith("</html>")
    assert external_references(page) == []
    assert "<script src" not in page and "Plotly.newPlot" in page  # plotly.js inlined
    assert (out / "index.html").read_text(encoding="utf-8") == page


def test_every_method_has_a_row_in_every_method_table(run):
    results, _, page = run
    names = list(results["methods"])
    assert ODD_NAME in names and len(names) == 10  # the scenario's 8, the oracle and the library oracle
    parsed = _parse(page)
    slot_tables = [(h, rows) for h, rows in parsed.tables if h.startswith("k = ")]
    assert [h for h, _ in slot_tables] == [f"k = {k}" for k in range(1, results["sizes"]["slots"] + 1)]
    timing = [rows for h, rows in parsed.tables if h == "Timings"]
    assert len(timing) == 1
    for rows in [rows for _, rows in slot_tables] + timing:
        assert [row[0] for row in rows[1:]] == names
    assert html.escape(ODD_NAME) in page and ODD_NAME not in page


def test_slot_tables_show_the_results_numbers(run):
    results, _, page = run
    checked = 0
    for heading, rows in _parse(page).tables:
        if not heading.startswith("k = "):
            continue
        slot = int(heading.removeprefix("k = ")) - 1
        header = [COLUMNS[h.removesuffix(" [95% CI]")] for h in rows[0][1:]]
        assert header[-1] == "gap_to_oracle" and "best_cost" in header and "failures" in header
        for row in rows[1:]:
            method = results["methods"][row[0]]
            for metric, cell in zip(header, row[1:]):
                data = method["gap_to_oracle"] if metric == "gap_to_oracle" else method["slots"].get(metric)
                if data is None:
                    assert cell == "–"
                    continue
                for text, key in zip(_interval(cell), ("mean", "low", "high")):
                    assert _shows(text, data[key][slot]), (row[0], metric, slot, key, text, data[key][slot])
                    checked += 1
    n_methods, n_slots = len(results["methods"]), results["sizes"]["slots"]
    assert checked == n_methods * n_slots * 5 * 3  # failures, best cost, f, regret, gap


def _headline_rows(page: str) -> tuple[list[str], dict[str, list[str]]]:
    (rows,) = [rows for heading, rows in _parse(page).tables
               if heading.startswith(("Did the learned lists beat", "All methods at N"))]
    return rows[0], {row[0].removesuffix(" (fixed list)"): row[1:] for row in rows[1:]}


def test_the_headline_has_a_row_per_n_with_the_room_captured(run):
    results, _, page = run
    n, envs = results["sizes"]["slots"], results["sizes"]["test"]
    (rows,) = [rows for heading, rows in _parse(page).tables if heading == "At every N"]
    assert rows[0][:3] == ["N", "best learned list at N", f"failures (of {envs}) vs the fixed list [95% CI]"]
    assert [int(row[0]) for row in rows[1:]] == list(range(1, min(n, 5) + 1))
    room = results["room_captured"]
    column = {name: i for i, name in enumerate(rows[0])}
    gain_at, room_at = column["oracle cheaper than the fixed list by"], column["room captured [95% CI]"]
    (first_at,) = [i for name, i in column.items() if name.endswith("stopping at the first success")]
    for row in rows[1:]:
        k, best = int(row[0]), row[1]
        assert results["methods"][best]["role"] == "learned"
        fails = results["methods"][best]["slots"]["failures"]["mean"][k - 1]
        assert row[2].startswith(f"{fails:.0f} vs "), row
        assert _shows(row[gain_at], room["oracle_gain_percent"][k - 1] / 100), row
        # stopping at the first success returns a success no cheaper than the best of the first k
        first = results["anytime"][best]["first_success_cost"][k - 1]
        assert first >= results["methods"][best]["slots"]["best_cost"]["mean"][k - 1] - 1e-9
        assert row[first_at].startswith(number(first)), row
        share = room["methods"][best]
        if share["mean"][k - 1] is None:
            assert row[room_at] == "–"
        else:
            mean, low, high = (100 * share[key][k - 1] for key in ("mean", "low", "high"))
            assert row[room_at].startswith(f"{mean:.0f}% [{low:.0f}, {high:.0f}]"), row
    trained = results["room_captured_train"]  # the same lists on their training environments
    assert set(trained["methods"]) == set(room["methods"])
    for name, share in trained["methods"].items():
        cost = np.asarray(results["methods"][name]["slots"]["best_cost"]["mean"])
        assert len(share["mean"]) == len(cost) and any(v is not None for v in share["mean"]), name


def test_the_first_section_is_the_headline_against_the_fixed_list(run):
    results, _, page = run
    n = results["sizes"]["slots"]
    first = html.unescape(re.search(r"<h2>([^<]+)</h2>", page)[1])
    assert first == f"Did the learned lists beat the best fixed list ({ODD_NAME})?"
    assert page.index("class=headline") < page.index("Results per slot")
    header, rows = _headline_rows(page)
    paired = results["versus_fixed_list"]["methods"]
    assert header == ["method", f"failures at N = {n} (of {results['sizes']['test']}) [95% CI]",
                      f"vs {ODD_NAME} (paired)", f"mean best cost at N = {n} [95% CI]", f"vs {ODD_NAME} (paired)"]
    assert set(rows) == set(results["methods"])
    for name, (fails, fails_vs, cost, cost_vs) in rows.items():
        slots = results["methods"][name]["slots"]
        for cell, key in ((fails, "failures"), (cost, "best_cost")):
            for text, which in zip(_interval(cell), ("mean", "low", "high")):
                assert _shows(text, slots[key][which][-1]), (name, key, which, cell)
        if name == ODD_NAME:
            assert fails_vs == cost_vs == "fixed list"
            continue
        for cell, key in ((fails_vs, "failures"), (cost_vs, "best_cost")):
            for text, which in zip(_interval(cell), ("mean", "low", "high")):
                assert _shows(text, paired[name][key][which][-1]), (name, key, which, cell)
    best = min((r for r in results["methods"] if results["methods"][r]["role"] == "learned"),
               key=lambda r: (results["methods"][r]["slots"]["failures"]["mean"][-1],
                              results["methods"][r]["slots"]["best_cost"]["mean"][-1]))
    assert f"{best}, the best learned list" in html.unescape(page)


def test_without_paired_differences_the_headline_says_so(run):
    results, out, _ = run
    unpaired = {k: v for k, v in results.items() if k != "versus_fixed_list"}
    page = render(unpaired, out)
    header, rows = _headline_rows(page)
    assert len(header) == 3 and f"vs {ODD_NAME}" not in " ".join(header)
    assert "these results carry no paired differences" in page
    assert set(rows) == set(results["methods"])


def test_header_keeps_the_run_date_and_a_short_normalizer(run, tmp_path):
    results, out, page = run
    assert f"(normalizer {results['objective']['normalizer']:.4g})" in page
    long = render({**results, "objective": {**results["objective"], "normalizer": 1296.989417709728}}, out)
    assert "(normalizer 1297)" in long and "1296.98" not in long
    dated = {**results, "run_date": "2025-03-04T05:06:07+00:00"}
    assert "run 2025-03-04 05:06 UTC" in render(dated, out)
    undated = {k: v for k, v in results.items() if k != "run_date"}
    (tmp_path / "results.json").write_text("{}")
    os.utime(tmp_path / "results.json", (1_700_000_000, 1_700_000_000))
    assert "run 2023-11-14 22:13 UTC" in render(undated, tmp_path)
    assert " · run " not in render(undated, None)


def test_figures_show_the_main_methods_and_hide_the_rest_one_click_away(run):
    results, _, page = run
    shown = {n for n, m in results["methods"].items() if m["role"] in ("learned", "oracle")
             or m["kind"] == "static_greedy"}
    hidden = set(results["methods"]) - shown
    assert hidden and shown
    for name in results["methods"]:
        item = re.search(rf"<span class='item( off)?' data-method='{re.escape(html.escape(name))}'", page)
        assert item and bool(item[1]) == (name in hidden), name
    figures = _figures(page)
    assert len(figures) >= 6
    for traces, layout in figures:
        for trace in traces:
            group = trace.get("legendgroup")
            if group in results["methods"]:
                assert trace.get("visible", True) == (True if group in shown else "legendonly"), group
        # titles are page text above each figure, clear of plotly's toolbar at the top
        assert not layout.get("title", {}).get("text") and layout["margin"]["t"] >= 30
    assert "<div class=figtitle>Failures vs. slots</div>" in page


def test_library_and_timing_tables_show_the_results_numbers(run):
    results, _, page = run
    tables = dict(_parse(page).tables)
    library = {row[0]: row[1:] for row in tables["Library"][1:]}
    for label, key in (("some library action succeeds", "some_action_succeeds"),
                       ("best single action's success rate", "best_single_action_success"),
                       ("share of the most frequent best action", "most_frequent_best_share")):
        for text, split in zip(library[label], ("train", "test")):
            assert _shows(text, results["library"][split][key]), (label, split, text)
    reference = library["reference first_action failure rate"]
    for text, split in zip(reference, ("train", "test")):
        stats = results["library"][split]
        rate, count = re.fullmatch(rf"({NUMBER}%) \((\d+)/(\d+)\)", text).group(1, 2)
        assert _shows(rate, stats["references"]["first_action"]["failure_rate"])
        assert int(count) == stats["references"]["first_action"]["failures"]
    timing = tables["Timings"]
    assert timing[0][:5] == ["method", "kind", "fit (s)", "predict per query, median (ms)", "p90 (ms)"]
    for row in timing[1:]:
        method = results["methods"][row[0]]
        assert row[1] == method["kind"]
        assert _shows(row[2], method["fit_s"])
        assert _shows(row[3], method["predict_ms_per_query"]["median"])


def test_report_from_results_json_is_the_same_page(run):
    """``python -m toolbox.report DIR`` renders from results.json alone."""
    results, out, page = run
    stored = json.loads((out / "results.json").read_text(encoding="utf-8"))
    again = render(stored, Path(out), stored.get("assets", ()))
    # what differs by design: plotly's random div ids (the run's date is the run's)
    varying = re.compile(r"[0-9a-f]{8}(?:-[0-9a-f]{4}){3}-[0-9a-f]{12}")
    assert varying.sub("", again) == varying.sub("", page)
