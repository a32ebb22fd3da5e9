"""The report's closed-loop section: every method acting on the same held-out runs, at every
budget N, against the domain's baseline and the best fixed list.

The words come from ``results["closed_loop_info"]``, which the domain declares
(:class:`toolbox.domain.ClosedLoopDomain`; see :mod:`toolbox.report.wording`). Results written
without it render with neutral words.
"""

from __future__ import annotations

from collections.abc import Mapping

import plotly.graph_objects as go

from toolbox.report.plots import fragment, layout, shown_methods
from toolbox.report.summary import closed_loop_headline
from toolbox.report.tables import esc, fmt
from toolbox.report.wording import NEUTRAL_INFO, closed_loop_info

__all__ = ["BASELINE_COLOUR", "NEUTRAL_INFO", "OTHER_COLOUR", "closed_loop_colours",
           "closed_loop_info", "closed_loop_section"]

BASELINE_COLOUR, OTHER_COLOUR = "#000000", "#555555"


def closed_loop_colours(results: Mapping, colors: Mapping[str, str]) -> dict[str, str]:
    """The colour of every policy of the closed loop: the report's colour of a method, else
    the domain's colour of a built-in, else black for the baseline and grey for the others."""
    info = closed_loop_info(results)
    out = {}
    for budget in (results.get("closed_loop") or {}).values():
        for name in budget["summary"]["methods"]:
            fallback = BASELINE_COLOUR if name == info["baseline"] else OTHER_COLOUR
            out.setdefault(name, colors.get(name, info["colours"].get(name, fallback)))
    return out


def closed_loop_section(results: Mapping, colors: Mapping[str, str]) -> str:
    """The section (empty if the run has no closed loop): a figure of the mean cost against N
    and one table per budget, each method's success rate (runs reaching the goal) beside its
    cost when the results carry one."""
    closed = results.get("closed_loop")
    if not closed:
        return ""
    info = closed_loop_info(results)
    names = info["display_names"]
    budgets = sorted(closed, key=int)
    headlines = {str(h["n"]): h for h in closed_loop_headline(results)}
    parts = [f"<h2>Closed loop</h2><p class=note>Every method drives the same runs ({esc(info['runs'])}). "
             "A run that does not reach its goal is charged its penalty. Percentages are the "
             f"paired difference of mean {esc(info['metric'])} against the baseline (and the best "
             "fixed list), with 95% bootstrap CIs over runs.</p>",
             f"<div class=fig>{_figure(results, closed, budgets, closed_loop_colours(results, colors), info)}</div>"]
    for b in budgets:
        summary = closed[b]["summary"]
        base = esc(names.get(summary["baseline"], summary["baseline"]))
        fixed = headlines[b]["fixed"]
        vs_fixed = {r["method"]: r["vs_fixed"] for r in headlines[b]["rows"]}
        success = any(m.get("success_rate") is not None for m in summary["methods"].values())
        rows = []
        for name, m in summary["methods"].items():
            vs = m.get("vs_baseline")
            vs_all = m.get("vs_baseline_finished_by_all")
            finished = m.get("mean_cost_finished_by_all")
            is_base, is_fixed = name == summary["baseline"], name == fixed
            fixed_cell = (f"<td>{'fixed list' if is_fixed else _percent(vs_fixed.get(name))}</td>" if fixed else "")
            rows.append(f"<tr><td>{esc(names.get(name, name))}</td><td>{m['mean_cost']:.1f} <span class=ci>"
                        f"[{m['low']:.1f}, {m['high']:.1f}]</span></td>{_success(m) if success else ''}"
                        f"<td>{'baseline' if is_base else _percent(vs)}</td>{fixed_cell}"
                        f"<td>{fmt(finished, '{:.1f}')}</td><td>{'baseline' if is_base else _percent(vs_all)}</td></tr>")
        fixed_head = f"<th>vs {esc(fixed)}</th>" if fixed else ""
        metric = esc(info["metric"])
        parts.append(f"<h3>N = {b}: {summary['runs']} runs, {summary['finished_by_all']} finished by every "
                     f"method</h3><div class=scroll><table><tr><th>method</th><th>mean {metric}, all runs "
                     f"[95% CI]</th>{'<th>success</th>' if success else ''}<th>vs {base}</th>{fixed_head}<th>mean, runs all finished</th>"
                     f"<th>vs {base}, runs all finished</th></tr>{''.join(rows)}</table></div>")
    return "".join(parts)


def _success(m: Mapping) -> str:
    rate = m.get("success_rate")
    return "<td>–</td>" if rate is None else f"<td>{rate:.1%}</td>"


def _percent(vs: Mapping | None) -> str:
    return "–" if not vs else f"{vs['percent']:+.1f}% [{vs['low']:+.1f}, {vs['high']:+.1f}]"


def _figure(results: Mapping, closed: Mapping, budgets: list[str], colors: Mapping[str, str],
            info: Mapping) -> str:
    fig = go.Figure()
    shown = shown_methods(results)
    names = list(dict.fromkeys(n for b in reversed(budgets) for n in closed[b]["summary"]["methods"]))
    for name in names:
        xs = [int(b) for b in budgets if name in closed[b]["summary"]["methods"]]
        ys = [closed[str(b)]["summary"]["methods"][name]["mean_cost"] for b in xs]
        lo = [closed[str(b)]["summary"]["methods"][name]["low"] for b in xs]
        hi = [closed[str(b)]["summary"]["methods"][name]["high"] for b in xs]
        rates = [closed[str(b)]["summary"]["methods"][name].get("success_rate") for b in xs]
        hover = [f"N = {x}: mean {info['metric']} {y:.1f}" + ("" if r is None else f", success {r:.1%}")
                 for x, y, r in zip(xs, ys, rates)]
        fig.add_trace(go.Scatter(x=xs, y=ys, name=info["display_names"].get(name, name), legendgroup=name,
                                 text=hover, hovertemplate="%{text}<extra>%{fullData.name}</extra>",
                                 mode="lines+markers", visible=True if name in shown else "legendonly",
                                 line=dict(color=colors[name], dash="dot" if name in info["dotted"] else "solid"),
                                 error_y=dict(type="data", symmetric=False,
                                              array=[h - y for h, y in zip(hi, ys)],
                                              arrayminus=[y - l for l, y in zip(lo, ys)])))
    layout(fig, height=380)
    fig.update_xaxes(title=f"N ({info['budget_label']})", type="log", tickvals=[int(b) for b in budgets])
    fig.update_yaxes(title=f"mean {info['metric']} per run")
    return fragment(fig, f"Mean {info['metric']} vs. N")
