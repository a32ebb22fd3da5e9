"""The report's plotly figures, as HTML fragments (plotly.js is inlined once by the page).

Curves in the style of the paper's Figure 3 (one line per method over the slots k, with its
95% CI band) and the quality-vs-compute figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from html import escape

import plotly.graph_objects as go

PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22", "#393b79", "#637939"]
DOTTED_ROLES = ("oracle", "reference")

_ROLES_OF_OLD_KINDS = {"conseqopt_classifier": "learned", "conseqopt_regressor": "learned",
                       "scp": "learned", "oracle": "oracle", "reference": "reference"}


def role(method: Mapping) -> str:
    """A method's role in results.json (``learned``, ``baseline``, ``oracle``, ``reference``);
    results written before roles existed carry only the kind."""
    return method.get("role") or _ROLES_OF_OLD_KINDS.get(method["kind"], "baseline")
"""Method kinds drawn dotted: they are yardsticks, not methods one would deploy."""


def method_colours(names: Sequence[str]) -> dict[str, str]:
    return {n: PALETTE[i % len(PALETTE)] for i, n in enumerate(names)}


def rgba(hex_color: str, alpha: float) -> str:
    r, g, b = (int(hex_color[i:i + 2], 16) for i in (1, 3, 5))
    return f"rgba({r},{g},{b},{alpha})"


def fragment(fig: go.Figure) -> str:
    """A figure as an HTML fragment that uses the page's plotly.js."""
    return fig.to_html(full_html=False, include_plotlyjs=False, config={"displaylogo": False})


def curve_figure(results: Mapping, metric: str, colors: Mapping[str, str], title: str,
                 yaxis: str, source: str = "slots") -> str:
    """``metric`` of every method against the slots k (``source="gap"``: the gap to the oracle)."""
    fig = go.Figure()
    for name, m in results["methods"].items():
        data = m["gap_to_oracle"] if source == "gap" else m["slots"].get(metric)
        if not data or any(v is None for v in data["mean"]):
            continue
        k = list(range(1, len(data["mean"]) + 1))
        color = colors[name]
        if len(k) > 1:
            fig.add_trace(go.Scatter(x=k + k[::-1], y=list(data["high"]) + list(data["low"])[::-1],
                                     mode="lines", fill="toself", fillcolor=rgba(color, 0.12),
                                     line=dict(width=0),
                                     hoverinfo="skip", showlegend=False, legendgroup=name))
        dash = "dot" if role(m) in DOTTED_ROLES else "solid"
        fig.add_trace(go.Scatter(
            x=k, y=data["mean"], mode="lines+markers", name=name, legendgroup=name,
            line=dict(color=color, width=2.2, dash=dash), marker=dict(size=6),
            error_y=dict(type="data", symmetric=False, visible=len(k) == 1,
                         array=[h - v for h, v in zip(data["high"], data["mean"])],
                         arrayminus=[v - lo for lo, v in zip(data["low"], data["mean"])]),
            hovertemplate=f"{escape(str(name))}<br>k=%{{x}}: %{{y:.4g}}<extra></extra>"))
    fig.update_layout(title=dict(text=title, font=dict(size=14)), height=360,
                      margin=dict(l=60, r=12, t=40, b=45), template="plotly_white",
                      showlegend=False, hovermode="closest")
    fig.update_xaxes(title="slots k (actions tried)", dtick=1 if len(results["methods"]) and
                     results["sizes"]["slots"] <= 12 else None)
    fig.update_yaxes(title=yaxis, rangemode="tozero" if metric != "value" else "normal")
    return fragment(fig)


def slot_figures(results: Mapping, colors: Mapping[str, str]) -> list[str]:
    """The per-slot curves: failures (if the objective counts them), best cost, cost with the
    fallback (if measured), objective, regret and the gap to the oracle."""
    methods = results["methods"].values()
    figs = []
    if any("failures" in m["slots"] for m in methods):
        figs.append(curve_figure(results, "failures", colors, "Failures vs. slots", "failures"))
    figs.append(curve_figure(results, "best_cost", colors, "Mean best cost vs. slots (failures charged "
                             "the penalty)", "mean best cost"))
    if any("cost_with_fallback" in m["slots"] for m in methods):
        figs.append(curve_figure(results, "cost_with_fallback", colors, "Mean cost with the measured "
                                 "fallback (its compute + its result)", "mean cost"))
    figs.append(curve_figure(results, "value", colors, "Objective f vs. slots", "f (higher is better)"))
    figs.append(curve_figure(results, "regret", colors, "Per-slot regret", "regret"))
    figs.append(curve_figure(results, "gap", colors, "Gap to the oracle (f)", "oracle f − method f",
                             source="gap"))
    return figs


def anytime_figure(results: Mapping, colors: Mapping[str, str]) -> str:
    """Failures against the actions tried per query (stop at the first success)."""
    data = results.get("anytime")
    if not data:
        return ""
    fig = go.Figure()
    extra = ["#555555", "#aaaaaa"]
    for i, (name, d) in enumerate(data.items()):
        color = colors.get(name, extra[i % 2])
        dash = "solid" if name in colors else "dash"
        fig.add_trace(go.Scatter(
            x=d["actions_per_query"], y=d["failures"], mode="lines+markers", name=name,
            line=dict(color=color, dash=dash, width=2), marker=dict(size=5),
            customdata=d["compute_s_per_query"],
            hovertemplate=(f"{escape(str(name))}<br>%{{x:.2f}} actions/query<br>%{{y}} failures"
                           "<br>%{customdata:.3f} s compute/query<extra></extra>")))
    fig.update_layout(title=dict(text="Quality vs. compute: actions tried per query (stop at the "
                                 "first success) vs. failures", font=dict(size=14)),
                      height=380, margin=dict(l=60, r=12, t=40, b=45), template="plotly_white",
                      legend=dict(font=dict(size=11)))
    fig.update_xaxes(title="mean actions evaluated per query", type="log")
    fig.update_yaxes(title="failures", rangemode="tozero")
    return fragment(fig)
