"""How much room the context leaves, and which candidate a cross-validated method chose.

Both read only ``results.json``: ``context_headroom`` (the best fixed list, the
per-environment oracle and context-cluster oracles on the held-out environments) and
``methods.NAME.selection`` (every candidate's fold scores).
"""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.report.tables import esc
from toolbox.report.wording import cost_wording


def _cell(entry: Mapping | None, k: int, pattern: str) -> str:
    if not entry:
        return "<td>–</td>"
    return (f"<td>{pattern.format(entry['mean'][k])} <span class=ci>[{pattern.format(entry['low'][k])}, "
            f"{pattern.format(entry['high'][k])}]</span></td>")


def headroom_section(results: Mapping) -> str:
    """A table per k: what a list that depends on the environment could gain at all."""
    room = results.get("context_headroom")
    if not room:
        return ""
    wording = cost_wording(results)
    label, unit = wording["cost_label"], wording["cost_unit"]
    lists = [name for name, value in room.items() if isinstance(value, Mapping)]
    n = len(next(iter(room[lists[0]].values()))["mean"])
    shown = sorted({0, min(2, n - 1), n - 1})
    head = "".join(f"<th>failures at k = {k + 1}</th><th>{esc(label)} at k = {k + 1}</th>" for k in shown)
    rows = []
    for name in lists:
        entry = room[name]
        rows.append(f"<tr><td>{esc(name)}</td>" + "".join(
            _cell(entry.get("failures"), k, "{:.0f}") + _cell(entry.get("best_cost"), k, "{:.3g}")
            for k in shown) + "</tr>")
    gain = room.get("oracle_gain_percent")
    gain_text = ("" if not gain else
                 "The per-environment oracle is cheaper than the fixed list by "
                 + ", ".join(f"{gain[k]:.1f}% at k = {k + 1}" for k in shown) + ". ")
    return ("<h2>Room for context</h2><p class=note>On the held-out environments, library actions "
            "only: the best fixed list learned on the training data, the best list per "
            "environment (the oracle), and one greedy list per k-means cluster of the training "
            f"contexts (each test environment gets its nearest cluster's list). {gain_text}"
            "A learned method cannot beat the fixed list by more than the oracle does; when the "
            f"cluster lists already get close to the oracle, the context carries the room.{' Unit: ' + esc(unit) + '.' if unit else ''}</p>"
            f"<div class=scroll><table><tr><th>list</th>{head}</tr>{''.join(rows)}</table></div>")


def selection_section(results: Mapping) -> str:
    """For each cross-validated method: its candidates' mean held-out objective and the choice."""
    parts = []
    for name, method in results.get("methods", {}).items():
        selection = method.get("selection")
        if not selection:
            continue
        rows = "".join(
            f"<tr><td>{esc(candidate)}{' <b>(chosen)</b>' if candidate == selection['chosen'] else ''}</td>"
            f"<td>{scores['mean_value']:.4f}</td><td>{', '.join(f'{v:.4f}' for v in scores['per_fold'])}</td></tr>"
            for candidate, scores in selection["candidates"].items())
        parts.append(f"<h3>{esc(name)}</h3><table><tr><th>candidate</th><th>mean objective (held out)</th>"
                     f"<th>per fold ({selection['folds']})</th></tr>{rows}</table>")
    if not parts:
        return ""
    return ("<h2>Cross-validated choices</h2><p class=note>Each candidate was fitted on all but one "
            "block of the training environments and scored on the held-out block (the mean objective "
            "over slots 1..N); the best was refitted on all of them.</p>" + "".join(parts))
