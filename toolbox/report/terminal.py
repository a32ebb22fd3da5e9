"""What ``python -m toolbox.run`` prints at its end: the headline of
:mod:`toolbox.report.summary` and :mod:`toolbox.report.per_n` as plain text."""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.report.per_n import per_n_sentences
from toolbox.report.summary import (
    closed_loop_headline,
    closed_loop_sentences,
    difference_text,
    number,
    offline_headline,
    offline_sentences,
    percent_text,
    rate_text,
)
from toolbox.report.wording import closed_loop_info, cost_wording


def terminal_summary(results: Mapping) -> str:
    """What a run prints at its end: the headline sentences, then a table per metric with N
    and units (for a domain that acts, the closed-loop table at every N)."""
    w = cost_wording(results)
    unit = f" ({w['cost_unit']})" if w["cost_unit"] else ""
    n = results["sizes"]["slots"]
    lines = [f"{results['scenario']['name']}: {results['sizes']['test']} test environments, "
             f"lists of N = {n}"]
    lines += closed_loop_sentences(results) or offline_sentences(results)
    per_n = per_n_sentences(results)
    if per_n:
        lines.append("\nat every N" + (", per state (offline)" if results.get("closed_loop") else "")
                     + ": the best learned list against the fixed list (paired, 95% CI)")
        lines += [f"  {line}" for line in per_n]
    info = closed_loop_info(results)
    for b in closed_loop_headline(results):
        lines.append(f"\nclosed loop, N = {b['n']} ({info['budget_label']}), {b['runs']} runs")
        width = min(48, max(len(r["label"]) for r in b["rows"]))
        lines.append(f"  {'method':{width}s} {'mean ' + info['metric']:>22s} {'success':>8s} "
                     f"{'vs ' + b['baseline_label']:>26s} {'vs fixed list':>26s}")
        for r in b["rows"]:
            lines.append(f"  {r['label'][:width]:{width}s} {number(r['mean']):>22s} {rate_text(r['success_rate']):>8s} "
                         f"{'baseline' if r['baseline'] else percent_text(r['vs_baseline']):>26s} "
                         f"{'fixed list' if r['fixed'] else percent_text(r['vs_fixed']):>26s}")
    h = offline_headline(results)
    cost_head = f"mean {w['cost_label']}{unit} @N={n}"
    fixed_head = f"vs {h['fixed']}" if h["fixed"] else ""
    lines.append(f"\nper test environment, the first N = {n} of each list"
                 + (" (paired differences against the fixed list, 95% CI)" if h["paired"] else ""))
    width = min(48, max(len(r["method"]) for r in h["rows"]))
    lines.append(f"  {'method':{width}s} {f'failures @N={n}':>14s} {cost_head:>{max(len(cost_head), 12)}s}"
                 + (f"  {fixed_head}" if h["paired"] else ""))
    for r in h["rows"]:
        fails = "–" if not r["failures"] else f"{r['failures']['mean']:.0f}"
        cost = number(r["best_cost"]["mean"]) if r["best_cost"] else "–"
        line = f"  {r['method'][:width]:{width}s} {fails:>14s} {cost:>{max(len(cost_head), 12)}s}"
        if h["paired"] and not r["fixed"]:
            line += "  " + "; ".join(
                f"{'failures' if k == 'failures' else w['cost_label']} {difference_text(d, k, '')}"
                for k in ("failures", "best_cost") if (d := r[f"{k}_vs_fixed"]))
        lines.append(line.rstrip())
    return "\n".join(lines)
