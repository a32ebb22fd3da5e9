"""The report's first screen (:mod:`toolbox.report.summary` as HTML): the headline sentences
and one table of every method in the run's own metric at N, against the best fixed list."""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.report.per_n import MIN_ROOM_PERCENT, per_n_headline, room_reason, room_text
from toolbox.report.summary import (
    closed_loop_headline,
    closed_loop_sentences,
    number,
    offline_headline,
    offline_sentences,
    signed,
    verdict,
)
from toolbox.report.tables import esc
from toolbox.report.wording import closed_loop_info, cost_wording

VERDICT_CLASS = {"better": "better", "worse": "worse", "no measurable difference": "same"}


def _marked(sentence: str) -> str:
    """A sentence with its verdicts coloured."""
    text = esc(sentence)
    for word, cls in VERDICT_CLASS.items():
        text = text.replace(f"({word})", f"(<span class={cls}>{word}</span>)")
    return f"<p>{text}</p>"


def _cell(main: str, ci: str = "", cls: str = "", stacked: bool = False) -> str:
    attr = f" class={cls}" if cls else ""
    gap = "<br>" if stacked else " "
    return f"<td{attr}>{main}" + (f"{gap}<span class=ci>{ci}</span>" if ci else "") + "</td>"


def _percent_cell(d: Mapping | None) -> str:
    if not d:
        return "<td>–</td>"
    cls = VERDICT_CLASS[verdict(d["low"], d["high"])]
    return _cell(f"{d['percent']:+.1f}%", f"[{d['low']:+.1f}, {d['high']:+.1f}]", cls, stacked=True)


def _difference_parts(d: Mapping, key: str, unit: str) -> tuple[str, str]:
    """A paired difference and its CI as text: failure counts as integers, costs with a unit."""
    if key == "failures":
        return f"{d['mean']:+.0f}", f"[{d['low']:+.0f}, {d['high']:+.0f}]"
    return signed(d["mean"], unit), f"[{signed(d['low'])}, {signed(d['high'])}]"


def _difference_cell(d: Mapping | None, key: str, unit: str) -> str:
    if not d:
        return "<td>–</td>"
    return _cell(*_difference_parts(d, key, unit), VERDICT_CLASS[d["verdict"]])


def _name(label: str, color: str | None, fixed: bool) -> str:
    swatch = f"<span class=swatch style='background:{color}'></span>" if color else ""
    return f"<td>{swatch}{esc(label)}{' <b>(fixed list)</b>' if fixed else ''}</td>"


def closed_loop_table(results: Mapping, colors: Mapping[str, str]) -> str:
    budgets = closed_loop_headline(results)
    info = closed_loop_info(results)
    if not budgets:
        return ""
    fixed = budgets[0]["fixed"]
    success = any(r.get("success_rate") is not None for b in budgets for r in b["rows"])
    width = 2 + bool(fixed) + success
    head = "".join(f"<th colspan={width} class=budget>N = {b['n']}</th>" for b in budgets)
    sub = "".join(f"<th>mean {esc(info['metric'])}<br>[95% CI]</th>" + ("<th>success</th>" if success else "")
                  + f"<th>vs {esc(b['baseline_label'])}</th>" + ("<th>vs fixed list</th>" if fixed else "")
                  for b in budgets)
    methods = list(dict.fromkeys(r["method"] for b in budgets for r in b["rows"]))
    rows = []
    for name in methods:
        entries = [{r["method"]: r for r in b["rows"]}.get(name) for b in budgets]
        first = next(e for e in entries if e)
        cells = [_name(first["label"], colors.get(name), first["fixed"])]
        for e in entries:
            if e is None:
                cells.append("<td>–</td>" * width)
                continue
            cells.append(_cell(number(e["mean"]), f"[{number(e['low'])}, {number(e['high'])}]", stacked=True))
            if success:
                rate = e.get("success_rate")
                cells.append("<td>–</td>" if rate is None else f"<td>{rate:.1%}</td>")
            cells.append("<td>baseline</td>" if e["baseline"] else _percent_cell(e["vs_baseline"]))
            if fixed:
                cells.append("<td>fixed list</td>" if e["fixed"] else _percent_cell(e["vs_fixed"]))
        rows.append(f"<tr{' class=fixed' if first['fixed'] else ''}>{''.join(cells)}</tr>")
    return (f"<div class=scroll><table><tr><th rowspan=2>method ({budgets[0]['runs']} closed-loop runs;<br>"
            f"N = {esc(info['budget_label'])})</th>{head}</tr><tr>{sub}</tr>"
            + "".join(rows) + "</table></div>")


def offline_table(results: Mapping, colors: Mapping[str, str]) -> str:
    h = offline_headline(results)
    w = cost_wording(results)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""
    has_failures = any(r["failures"] for r in h["rows"])
    n, envs = h["n"], h["environments"]
    vs = f"vs {esc(h['fixed'])} (paired)" if h["paired"] else None
    head = "<th>method</th>"
    if has_failures:
        head += f"<th>failures at N = {n} (of {envs}) [95% CI]</th>" + (f"<th>{vs}</th>" if vs else "")
    head += f"<th>{esc(w['axis'])} at N = {n} [95% CI]</th>" + (f"<th>{vs}</th>" if vs else "")
    rows = []
    for r in h["rows"]:
        cells = [_name(r["method"], colors.get(r["method"]), r["fixed"])]
        for key, pattern in (("failures", "{:.0f}"), ("best_cost", None)):
            if key == "failures" and not has_failures:
                continue
            d = r[key]
            fmt = (lambda v: pattern.format(v)) if pattern else number
            cells.append(_cell(fmt(d["mean"]), f"[{fmt(d['low'])}, {fmt(d['high'])}]") if d else "<td>–</td>")
            if vs:
                cells.append("<td>fixed list</td>" if r["fixed"] else
                             _difference_cell(r[f"{key}_vs_fixed"], key, unit))
        rows.append(f"<tr{' class=fixed' if r['fixed'] else ''}>{''.join(cells)}</tr>")
    return f"<div class=scroll><table><tr>{head}</tr>{''.join(rows)}</table></div>"


def per_n_table(results: Mapping, colors: Mapping[str, str], title: str = "At every N") -> str:
    """At every shown N: the best learned list against the fixed list, and the room captured."""
    entries = per_n_headline(results)
    if not entries:
        return ""
    w = cost_wording(results)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""
    envs = results["sizes"]["test"]
    has_failures = any(e["fixed_failures"] and e["fixed_failures"]["mean"] for e in entries) or any(
        r["failures"] and r["failures"]["mean"] for e in entries for r in e["rows"])
    first_mode = any(r["first_cost"] is not None for e in entries for r in e["rows"])
    head = ("<th>N</th><th style='text-align:left'>best learned list at N</th>"
            + (f"<th>failures (of {envs})<br>vs the fixed list [95% CI]</th>" if has_failures else "")
            + f"<th>mean {esc(w['cost_label'])}<br>vs the fixed list [95% CI]</th>"
            + (f"<th>mean {esc(w['cost_label'])} stopping<br>at the first success</th>" if first_mode else "")
            + "<th>oracle cheaper than the fixed list by</th><th>room captured [95% CI]</th>"
            "<th>learned lists better than the fixed list</th>")
    rows = []
    for e in entries:
        best = next((r for r in e["rows"] if r["method"] == e["best"]), None)
        if best is None:
            continue
        color = colors.get(best["method"])
        swatch = f"<span class=swatch style='background:{color}'></span>" if color else ""
        cells = [f"<td>{e['k']}</td>", f"<td style='text-align:left'>{swatch}{esc(best['method'])}</td>"]
        for key in ("failures", "best_cost"):
            if key == "failures" and not has_failures:
                continue
            mine, theirs, d = best[key], e[f"fixed_{key}"], best[f"{key}_vs_fixed"]
            shown = (lambda v: f"{v:.0f}") if key == "failures" else (lambda v: number(v) + unit)
            main = "–" if not mine else shown(mine["mean"]) + ("" if not theirs else f" vs {shown(theirs['mean'])}")
            if d:
                diff, ci = _difference_parts(d, key, unit)
                cells.append(_cell(main, f"{diff} {ci}", VERDICT_CLASS[d["verdict"]], stacked=True))
            else:
                cells.append(_cell(main))
        if first_mode:
            mine, theirs = best["first_cost"], e["fixed_first_cost"]
            cells.append(_cell("–" if mine is None else number(mine) + unit
                               + ("" if theirs is None else f" vs {number(theirs)}{unit}")))
        gain = e["oracle_gain_percent"]
        cells.append("<td>–</td>" if gain is None else f"<td>{gain:.1f}%</td>")
        room = best["room"]
        low_room = gain is not None and gain < MIN_ROOM_PERCENT
        why = room_reason(e, best)
        cells.append(f"<td>{esc(room_text(room))}" + ("<br><span class=ci>little room</span>" if low_room else "")
                     + (f"<br><span class=ci>why: {esc(why)}</span>" if why else "") + "</td>")
        n_learned = sum(1 for r in e["rows"] if r["best_cost"])
        beats = [f"{e['beats'][key]} of {n_learned} on {label}" for key, label in
                 (("failures", "failures"), ("best_cost", w["cost_label"]))
                 if (key != "failures" or has_failures) and any(r[f"{key}_vs_fixed"] for r in e["rows"])]
        cells.append(f"<td>{esc('; '.join(beats)) or '–'}</td>")
        rows.append(f"<tr>{''.join(cells)}</tr>")
    estimated = any(r["room"] and r["room"].get("estimated") for e in entries for r in e["rows"])
    note = ("Per list length N: the learned list with the fewest failures (then the lowest cost) at "
            "that N, its numbers against the best fixed list's (paired per test environment, 95% "
            "bootstrap CI), and the share of the room it captured: (fixed − learned) / (fixed − "
            "oracle) in mean " + esc(w["cost_label"]) + ", the oracle being the cheapest library "
            "action per environment. Where a list takes less than half the room, \"why\" gives the "
            "share the same list takes on its own training environments. Failures and costs are "
            "best of N (all N actions evaluated, the cheapest success kept: plan(mode=\"best\"))"
            + ("; stopping at the first success instead (plan's default, mode=\"first\") gives "
               "the same failures and the cost of the column beside them." if first_mode else ".")
            + (" ≈: computed from the means, since these results predate the paired CI of the share."
               if estimated else ""))
    return (f"<h3>{esc(title)}</h3><div class=scroll><table><tr>{head}</tr>{''.join(rows)}</table></div>"
            f"<p class=ci>{note}</p>")


def headline_section(results: Mapping, colors: Mapping[str, str]) -> str:
    """The first screen of the report."""
    closed = results.get("closed_loop")
    h = offline_headline(results)
    fixed = f"the best fixed list ({esc(h['fixed'])})" if h["fixed"] else "the baselines"
    if closed:
        info = closed_loop_info(results)
        sentences = "".join(_marked(s) for s in closed_loop_sentences(results))
        note = (f"Closed loop: every method drives the same runs; mean {esc(info['metric'])} per run "
                "(failed runs charged their penalty) beside its success (the share of runs that reach the "
                "goal); percentages are paired differences over runs "
                "with 95% bootstrap CIs: green is better with confidence, red worse, grey no "
                "measurable difference. The per-state (offline) results follow the closed loop.")
        table = closed_loop_table(results, colors)
    else:
        sentences = "".join(_marked(s) for s in offline_sentences(results))
        paired = ("differences are paired per test environment (95% bootstrap CI): green is better "
                  "with confidence, red worse, grey no measurable difference" if h["paired"] else
                  "these results carry no paired differences: the intervals are each method's own "
                  "95% bootstrap CI")
        note = (f"Every method at N = {h['n']}, the list's first N actions on each of the "
                f"{h['environments']} test environments; {paired}.")
        table = offline_table(results, colors)
    per_n = per_n_table(results, colors, "At every N, per state (offline)" if closed else "At every N")
    if closed:  # the closed loop first, the per-state list lengths after it
        body = f"{table}<p class=ci>{note}</p>{per_n}"
    else:
        body = per_n + (f"<h3>All methods at N = {h['n']}</h3>" if per_n else "") + f"{table}<p class=ci>{note}</p>"
    return f"<section class=headline><h2>Did the learned lists beat {fixed}?</h2>{sentences}{body}</section>"
