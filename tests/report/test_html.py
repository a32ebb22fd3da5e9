"""The HTML report of a real (small) synthetic run: self-contained, one row per method in every
table, and the numbers on the page are the numbers in the results."""

import html
import json
import re
from decimal import Decimal
from html.parser import HTMLParser
from pathlib import Path

import pytest

from tests.conftest import ROOT, external_references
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
    """Tables (under their last heading) as rows of cell texts, and the headline cards."""

    def __init__(self):
        super().__init__()
        self.tables: list[tuple[str, list[list[str]]]] = []
        self.cards: list[dict[str, str]] = []
        self.heading, self._text, self._cell, self._card_part = "", None, None, None

    def handle_starttag(self, tag, attrs):
        cls = dict(attrs).get("class")
        if tag in ("h2", "h3"):
            self._text = []
        elif tag == "table":
            self.tables.append((self.heading, []))
        elif tag == "tr":
            self.tables[-1][1].append([])
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "div" and cls == "card":
            self.cards.append({})
        elif tag == "div" and cls in ("l", "v", "d"):
            self._card_part = (cls, [])

    def handle_endtag(self, tag):
        if tag in ("h2", "h3") and self._text is not None:
            self.heading, self._text = "".join(self._text).strip(), None
        elif tag in ("td", "th") and self._cell is not None:
            self.tables[-1][1][-1].append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "div" and self._card_part is not None:
            key, parts = self._card_part
            self.cards[-1][key] = "".join(parts).strip()
            self._card_part = None

    def handle_data(self, data):
        for sink in (self._text, self._cell, self._card_part and self._card_part[1]):
            if sink is not None:
                sink.append(data)


def _parse(page: str) -> _Page:
    parsed = _Page()
    parsed.feed(page)
    return parsed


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


def test_headline_cards_are_the_last_slot_of_the_learners_and_the_oracle(run):
    results, _, page = run
    methods, n = results["methods"], results["sizes"]["slots"]
    cards = _parse(page).cards
    expected = ["ConSeqOpt regression", "ConSeqOpt classification (SVM)", "oracle"]
    assert [c["l"] for c in cards[:3]] == [f"{name} at N={n}" for name in expected]
    for card, name in zip(cards, expected):
        slots = methods[name]["slots"]
        assert _shows(card["v"], slots["best_cost"]["mean"][-1])
        failures = re.fullmatch(r"(\d+) failures, mean best cost", card["d"])
        assert failures and int(failures[1]) == slots["failures"]["mean"][-1]
    reference = results["library"]["test"]["references"]["first_action"]
    assert cards[3]["l"] == "reference first_action" and len(cards) == 4
    assert _shows(cards[3]["v"], reference["mean_cost"])
    assert cards[3]["d"] == f"{reference['failures']} failures, mean cost"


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
    # what differs by design: the time of rendering and plotly's random div ids
    varying = re.compile(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC|[0-9a-f]{8}(?:-[0-9a-f]{4}){3}-[0-9a-f]{12}")
    assert varying.sub("", again) == varying.sub("", page)
