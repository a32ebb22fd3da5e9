"""The report's plotly figures, as HTML fragments (plotly.js is inlined once by the page).

Curves in the style of the paper's Figure 3 (one line per method over the slots k, with its
95% CI band) and the quality-vs-compute figure. Each figure's title is page text above it (the
plotly toolbar would cover a title drawn inside); the main methods (:func:`shown_methods`) are
drawn, the others are one click away in the page's legend (``visible="legendonly"``, traces
grouped by method name).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from html import escape

import plotly.graph_objects as go

from toolbox.report.wording import closed_loop_info, cost_wording

PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22", "#393b79", "#637939", "#843c39", "#7b4173", "#3182bd",
           "#e6550d", "#31a354", "#756bb1", "#636363", "#ad494a"]
DOTTED_ROLES = ("oracle", "reference")
"""Method roles drawn dotted: they are yardsticks, not methods one would deploy."""

_ROLES_OF_OLD_KINDS = {"conseqopt_classifier": "learned", "conseqopt_regressor": "learned",
                       "scp": "learned", "oracle": "oracle", "reference": "reference"}


def role(method: Mapping) -> str:
    """A method's role in results.json (``learned``, ``baseline``, ``oracle``, ``reference``);
    results written before roles existed carry only the kind."""
    return method.get("role") or _ROLES_OF_OLD_KINDS.get(method["kind"], "baseline")


def shown_methods(results: Mapping) -> set[str]:
    """Methods drawn when the page opens: the learned ones, the best fixed list (static
    greedy), the oracles and the closed loop's baseline; the others start hidden."""
    shown = {n for n, m in (results.get("methods") or {}).items()
             if role(m) in ("learned", "oracle") or m["kind"] == "static_greedy"}
    if results.get("closed_loop"):
        shown.add(closed_loop_info(results)["baseline"])
    return shown


def method_colours(names: Sequence[str]) -> dict[str, str]:
    return {n: PALETTE[i % len(PALETTE)] for i, n in enumerate(names)}


def rgba(hex_color: str, alpha: float) -> str:
    r, g, b = (int(hex_color[i:i + 2], 16) for i in (1, 3, 5))
    return f"rgba({r},{g},{b},{alpha})"


def fragment(fig: go.Figure, title: str = "") -> str:
    """A figure as an HTML fragment that uses the page's plotly.js, under its title."""
    heading = f"<div class=figtitle>{escape(title)}</div>" if title else ""
    return heading + fig.to_html(full_html=False, include_plotlyjs=False, config={"displaylogo": False})


def layout(fig: go.Figure, height: int = 340) -> None:
    """The common look: no in-figure title or legend (both are page text), room for the toolbar."""
    fig.update_layout(height=height, margin=dict(l=64, r=14, t=34, b=48), template="plotly_white",
                      showlegend=False, hovermode="closest")


def curve_figure(results: Mapping, metric: str, colors: Mapping[str, str], title: str,
                 yaxis: str, source: str = "slots") -> str:
    """``metric`` of every method against the slots k (``source="gap"``: the gap to the oracle)."""
    fig = go.Figure()
    shown = shown_methods(results)
    for name, m in results["methods"].items():
        data = m["gap_to_oracle"] if source == "gap" else m["slots"].get(metric)
        if not data or any(v is None for v in data["mean"]):
            continue
        k = list(range(1, len(data["mean"]) + 1))
        color = colors[name]
        visible = True if name in shown else "legendonly"
        if len(k) > 1:
            fig.add_trace(go.Scatter(x=k + k[::-1], y=list(data["high"]) + list(data["low"])[::-1],
                                     mode="lines", fill="toself", fillcolor=rgba(color, 0.12),
                                     line=dict(width=0), visible=visible,
                                     hoverinfo="skip", showlegend=False, legendgroup=name))
        dash = "dot" if role(m) in DOTTED_ROLES else "solid"
        fig.add_trace(go.Scatter(
            x=k, y=data["mean"], mode="lines+markers", name=name, legendgroup=name, visible=visible,
            line=dict(color=color, width=2.2, dash=dash), marker=dict(size=6),
            error_y=dict(type="data", symmetric=False, visible=len(k) == 1,
                         array=[h - v for h, v in zip(data["high"], data["mean"])],
                         arrayminus=[v - lo for lo, v in zip(data["low"], data["mean"])]),
            hovertemplate=f"{escape(str(name))}<br>k=%{{x}}: %{{y:.4g}}<extra></extra>"))
    layout(fig)
    fig.update_xaxes(title="slots k (actions tried)", dtick=1 if results["sizes"]["slots"] <= 12 else None)
    fig.update_yaxes(title=yaxis, rangemode="tozero" if metric != "value" else "normal")
    return fragment(fig, title)


def slot_figures(results: Mapping, colors: Mapping[str, str]) -> list[str]:
    """The per-slot curves: failures (if the objective counts them), best cost, cost with the
    fallback (if measured), objective, regret and the gap to the oracle."""
    methods = results["methods"].values()
    axis = cost_wording(results)["axis"]
    figs = []
    if any("failures" in m["slots"] for m in methods):
        figs.append(curve_figure(results, "failures", colors, "Failures vs. slots",
                                 f"failures (of {results['sizes']['test']})"))
    figs.append(curve_figure(results, "best_cost", colors, f"{axis[0].upper()}{axis[1:]} vs. slots "
                             "(failures charged the penalty)", axis))
    if any("cost_with_fallback" in m["slots"] for m in methods):
        figs.append(curve_figure(results, "cost_with_fallback", colors, "With the measured fallback "
                                 "(its compute + its result) where the list fails", axis))
    figs.append(curve_figure(results, "value", colors, "Objective f vs. slots", "f (higher is better)"))
    figs.append(curve_figure(results, "regret", colors, "Per-slot regret", "regret (f)"))
    figs.append(curve_figure(results, "gap", colors, "Gap to the oracle (f)", "oracle f − method f",
                             source="gap"))
    return figs


def anytime_figure(results: Mapping, colors: Mapping[str, str]) -> str:
    """Failures against the actions tried per query (stop at the first success)."""
    data = results.get("anytime")
    if not data:
        return ""
    fig = go.Figure()
    shown = shown_methods(results)
    extra = ["#555555", "#aaaaaa"]
    for i, (name, d) in enumerate(data.items()):
        own = name in colors
        fig.add_trace(go.Scatter(
            x=d["actions_per_query"], y=d["failures"], mode="lines+markers", name=name,
            legendgroup=name, showlegend=not own,
            visible=True if name in shown or not own else "legendonly",
            line=dict(color=colors.get(name, extra[i % 2]), dash="solid" if own else "dash", width=2),
            marker=dict(size=5), customdata=d["compute_s_per_query"],
            hovertemplate=(f"{escape(str(name))}<br>%{{x:.2f}} actions/query<br>%{{y}} failures"
                           "<br>%{customdata:.3f} s compute/query<extra></extra>")))
    layout(fig, height=380)
    fig.update_layout(showlegend=True, legend=dict(font=dict(size=11), x=1, xanchor="right", y=1))
    fig.update_xaxes(title="mean actions evaluated per query", type="log")
    fig.update_yaxes(title=f"failures (of {results['sizes']['test']})", rangemode="tozero")
    return fragment(fig, "Quality vs. compute: actions tried per query (stop at the first success) "
                         "vs. failures")
