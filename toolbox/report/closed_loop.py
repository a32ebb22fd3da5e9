"""The report's closed-loop section: every method acting on the same held-out runs, at every
budget N, against the domain's baseline.

The words come from ``results["closed_loop_info"]``, which the domain declares
(:class:`toolbox.domain.ClosedLoopDomain`): ``baseline`` (a built-in policy's name),
``metric`` (what a run costs), ``budget_label`` (what N counts), ``display_names`` of the
built-in policies, and optionally ``runs`` (what the runs are), ``colours`` (of the built-in
policies) and ``dotted`` (built-ins drawn dotted). Results written without it render with
neutral words.
"""

from __future__ import annotations

from collections.abc import Mapping

import plotly.graph_objects as go

from toolbox.report.plots import fragment
from toolbox.report.tables import esc, fmt

NEUTRAL_INFO = {"metric": "cost", "budget_label": "actions per step", "runs": "held-out starts and goals",
                "display_names": {}, "colours": {}, "dotted": []}
BASELINE_COLOUR, OTHER_COLOUR = "#000000", "#555555"


def closed_loop_info(results: Mapping) -> dict:
    """``results["closed_loop_info"]`` over the neutral defaults; the baseline defaults to
    the one the summaries were computed against."""
    info = {**NEUTRAL_INFO, **(results.get("closed_loop_info") or {})}
    if "baseline" not in info:
        summaries = [b["summary"] for b in (results.get("closed_loop") or {}).values()]
        info["baseline"] = summaries[0].get("baseline") if summaries else None
    return info


def closed_loop_section(results: Mapping, colors: Mapping[str, str]) -> str:
    """The section (empty if the run has no closed loop): a figure of the mean cost against N
    and one table per budget."""
    closed = results.get("closed_loop")
    if not closed:
        return ""
    info = closed_loop_info(results)
    names = info["display_names"]
    budgets = sorted(closed, key=int)
    parts = [f"<h2>Closed loop</h2><p class=note>Every method drives the same runs ({esc(info['runs'])}). "
             "A run that does not reach its goal is charged its penalty. Percentages are the "
             f"paired difference of mean {esc(info['metric'])} against the baseline, with 95% "
             "bootstrap CIs over runs.</p>",
             f"<div class=fig>{_figure(closed, budgets, colors, info)}</div>"]
    for b in budgets:
        summary = closed[b]["summary"]
        base = esc(names.get(summary["baseline"], summary["baseline"]))
        rows = []
        for name, m in summary["methods"].items():
            vs = m.get("vs_baseline")
            vs_all = m.get("vs_baseline_finished_by_all")
            finished = m.get("mean_cost_finished_by_all")
            rows.append(f"<tr><td>{esc(names.get(name, name))}</td><td>{m['mean_cost']:.1f}</td><td class=ci>"
                        f"[{m['low']:.1f}, {m['high']:.1f}]</td><td>{m['success_rate']:.1%}</td>"
                        f"<td>{_percent(vs)}</td><td>{fmt(finished, '{:.1f}')}</td>"
                        f"<td>{_percent(vs_all)}</td></tr>")
        parts.append(f"<h3>N = {b}: {summary['runs']} runs, {summary['finished_by_all']} finished by every "
                     f"method</h3><table><tr><th>method</th><th>mean cost (all runs)</th><th>95% CI</th>"
                     f"<th>success</th><th>vs {base}</th><th>mean cost (runs all finished)</th>"
                     f"<th>vs {base} (runs all finished)</th></tr>{''.join(rows)}</table>")
    return "".join(parts)


def _percent(vs: Mapping | None) -> str:
    return "–" if not vs else f"{vs['percent']:+.1f}% [{vs['low']:+.1f}, {vs['high']:+.1f}]"


def _figure(closed: Mapping, budgets: list[str], colors: Mapping[str, str], info: Mapping) -> str:
    fig = go.Figure()
    names = list(dict.fromkeys(n for b in reversed(budgets) for n in closed[b]["summary"]["methods"]))
    for name in names:
        xs = [int(b) for b in budgets if name in closed[b]["summary"]["methods"]]
        ys = [closed[str(b)]["summary"]["methods"][name]["mean_cost"] for b in xs]
        lo = [closed[str(b)]["summary"]["methods"][name]["low"] for b in xs]
        hi = [closed[str(b)]["summary"]["methods"][name]["high"] for b in xs]
        fallback = BASELINE_COLOUR if name == info["baseline"] else OTHER_COLOUR
        color = colors.get(name, info["colours"].get(name, fallback))
        fig.add_trace(go.Scatter(x=xs, y=ys, name=info["display_names"].get(name, name),
                                 mode="lines+markers",
                                 line=dict(color=color, dash="dot" if name in info["dotted"] else "solid"),
                                 error_y=dict(type="data", symmetric=False,
                                              array=[h - y for h, y in zip(hi, ys)],
                                              arrayminus=[y - l for l, y in zip(lo, ys)])))
    fig.update_layout(title=dict(text=f"Mean {info['metric']} vs. N", font=dict(size=14)),
                      height=380, margin=dict(l=60, r=12, t=40, b=45), template="plotly_white")
    fig.update_xaxes(title=f"N ({info['budget_label']})", type="log", tickvals=[int(b) for b in budgets])
    fig.update_yaxes(title=f"mean {info['metric']}")
    return fragment(fig)
