"""The HTML report: one self-contained file (plotly.js inlined once, no CDN, no fonts).

Figures in the style of the paper's Figure 3 (failures and mean cost vs. slots, one line
per method with its 95% CI band), per-slot tables with CIs, regret, the gap to the oracle,
timings, library statistics, and the pictures and meshcat recordings a domain provides.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import plotly.graph_objects as go
from plotly.offline import get_plotlyjs

from toolbox.files import atomic_write_text

PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22", "#393b79", "#637939"]

CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:0;color:#1d2327;background:#f6f7f9}
main{max-width:1180px;margin:0 auto;padding:24px 28px 60px}
h1{font-size:26px;margin:0 0 4px} h2{font-size:19px;margin:34px 0 10px;border-bottom:1px solid #dde1e6;padding-bottom:4px}
h3{font-size:15px;margin:18px 0 6px}
.sub{color:#5b6670;margin:0 0 14px;font-size:14px}
.cards{display:flex;flex-wrap:wrap;gap:12px;margin:16px 0}
.card{background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:12px 16px;min-width:170px;flex:1}
.card .v{font-size:24px;font-weight:600} .card .l{font-size:12px;color:#5b6670;text-transform:uppercase;letter-spacing:.04em}
.card .d{font-size:12px;color:#5b6670}
table{border-collapse:collapse;background:#fff;font-size:13px;margin:6px 0 12px;width:100%}
th,td{border:1px solid #dde1e6;padding:4px 8px;text-align:right;white-space:nowrap}
th{background:#eef1f4;font-weight:600} td:first-child,th:first-child{text-align:left}
.ci{color:#5b6670;font-size:11px}
.scroll{overflow-x:auto}
.grid{display:grid;grid-template-columns:1fr 1fr;gap:14px}
.fig{background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:4px}
.note{font-size:13px;color:#3c454d;max-width:900px}
.swatch{display:inline-block;width:10px;height:10px;border-radius:2px;margin-right:6px}
img.asset{max-width:100%;border:1px solid #dde1e6;border-radius:6px;background:#fff}
.assets{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:14px}
.assets figure{margin:0;background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:8px}
figcaption{font-size:12px;color:#5b6670;margin-top:4px}
code{background:#eef1f4;padding:1px 4px;border-radius:3px}
details{margin:8px 0} summary{cursor:pointer;color:#1f5fa8}
pre{background:#fff;border:1px solid #dde1e6;padding:8px;overflow:auto;font-size:12px}
"""

METRICS = {
    "failures": ("Failures", "environments with no success in the first k", "{:.0f}"),
    "best_cost": ("Mean best cost", "mean over environments of the cheapest of the first k", "{:.3g}"),
    "value": ("Objective f", "mean objective of the first k (higher is better)", "{:.3f}"),
    "regret": ("Regret at slot k", "best available marginal gain minus the one achieved", "{:.3f}"),
    "cost_with_fallback": ("Cost with fallback", "failed lists charged the fallback's measured time", "{:.3g}"),
}


def _esc(text) -> str:
    return html.escape(str(text))


def _colors(names: Sequence[str]) -> dict[str, str]:
    return {n: PALETTE[i % len(PALETTE)] for i, n in enumerate(names)}


def _rgba(hex_color: str, alpha: float) -> str:
    r, g, b = (int(hex_color[i:i + 2], 16) for i in (1, 3, 5))
    return f"rgba({r},{g},{b},{alpha})"


def _curve_figure(results: Mapping, metric: str, colors: Mapping[str, str], title: str,
                  yaxis: str, source: str = "slots") -> str:
    fig = go.Figure()
    for name, m in results["methods"].items():
        data = m["gap_to_oracle"] if source == "gap" else m["slots"].get(metric)
        if not data or any(v is None for v in data["mean"]):
            continue
        k = list(range(1, len(data["mean"]) + 1))
        color = colors[name]
        if len(k) > 1:
            fig.add_trace(go.Scatter(x=k + k[::-1], y=list(data["high"]) + list(data["low"])[::-1],
                                     mode="lines", fill="toself", fillcolor=_rgba(color, 0.12),
                                     line=dict(width=0),
                                     hoverinfo="skip", showlegend=False, legendgroup=name))
        dash = "dot" if m["kind"] in ("oracle", "reference") else "solid"
        fig.add_trace(go.Scatter(
            x=k, y=data["mean"], mode="lines+markers", name=name, legendgroup=name,
            line=dict(color=color, width=2.2, dash=dash), marker=dict(size=6),
            error_y=dict(type="data", symmetric=False, visible=len(k) == 1,
                         array=[h - v for h, v in zip(data["high"], data["mean"])],
                         arrayminus=[v - lo for lo, v in zip(data["low"], data["mean"])]),
            hovertemplate=f"{_esc(name)}<br>k=%{{x}}: %{{y:.4g}}<extra></extra>"))
    fig.update_layout(title=dict(text=title, font=dict(size=14)), height=360,
                      margin=dict(l=60, r=12, t=40, b=45), template="plotly_white",
                      showlegend=False, hovermode="closest")
    fig.update_xaxes(title="slots k (actions tried)", dtick=1 if len(results["methods"]) and
                     results["sizes"]["slots"] <= 12 else None)
    fig.update_yaxes(title=yaxis, rangemode="tozero" if metric != "value" else "normal")
    return fig.to_html(full_html=False, include_plotlyjs=False, config={"displaylogo": False})


def _legend(colors: Mapping[str, str], results: Mapping) -> str:
    items = []
    for name, color in colors.items():
        dotted = results["methods"][name]["kind"] in ("oracle", "reference")
        style = f"background:{color}" if not dotted else f"border:2px dotted {color};width:8px;height:8px"
        items.append(f"<span style='margin-right:14px;white-space:nowrap'><span class=swatch "
                     f"style='{style}'></span>{_esc(name)}</span>")
    return " ".join(items)


def _anytime_figure(results: Mapping, colors: Mapping[str, str]) -> str:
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
            hovertemplate=(f"{_esc(name)}<br>%{{x:.2f}} actions/query<br>%{{y}} failures"
                           "<br>%{customdata:.3f} s compute/query<extra></extra>")))
    fig.update_layout(title=dict(text="Quality vs. compute: actions tried per query (stop at the "
                                 "first success) vs. failures", font=dict(size=14)),
                      height=380, margin=dict(l=60, r=12, t=40, b=45), template="plotly_white",
                      legend=dict(font=dict(size=11)))
    fig.update_xaxes(title="mean actions evaluated per query", type="log")
    fig.update_yaxes(title="failures", rangemode="tozero")
    return fig.to_html(full_html=False, include_plotlyjs=False, config={"displaylogo": False})


def _closed_loop(results: Mapping, colors: Mapping[str, str]) -> str:
    closed = results.get("closed_loop")
    if not closed:
        return ""
    budgets = sorted(closed, key=int)
    parts = ["<h2>Closed loop</h2><p class=note>Every method drives the same runs (start and goal "
             "pairs on held-out maps). A run that does not reach its goal is charged its penalty. "
             "Percentages are the paired difference of mean traversal cost against the baseline, "
             "with 95% bootstrap CIs over runs.</p>"]
    fig = go.Figure()
    names = list(dict.fromkeys(n for b in reversed(budgets) for n in closed[b]["summary"]["methods"]))
    extra = {"green_kelly": "#000000", "oracle": "#7f7f7f", "random_order": "#e377c2"}
    for name in names:
        xs = [int(b) for b in budgets if name in closed[b]["summary"]["methods"]]
        ys = [closed[str(b)]["summary"]["methods"][name]["mean_cost"] for b in xs]
        lo = [closed[str(b)]["summary"]["methods"][name]["low"] for b in xs]
        hi = [closed[str(b)]["summary"]["methods"][name]["high"] for b in xs]
        color = colors.get(name, extra.get(name, "#555555"))
        fig.add_trace(go.Scatter(x=xs, y=ys, name=name, mode="lines+markers",
                                 line=dict(color=color, dash="dot" if name == "oracle" else "solid"),
                                 error_y=dict(type="data", symmetric=False,
                                              array=[h - y for h, y in zip(hi, ys)],
                                              arrayminus=[y - l for l, y in zip(lo, ys)])))
    fig.update_layout(title=dict(text="Mean traversal cost vs. trajectories per step N", font=dict(size=14)),
                      height=380, margin=dict(l=60, r=12, t=40, b=45), template="plotly_white")
    fig.update_xaxes(title="N (trajectories costed per step)", type="log", tickvals=[int(b) for b in budgets])
    fig.update_yaxes(title="mean traversal cost")
    parts.append(f"<div class=fig>{fig.to_html(full_html=False, include_plotlyjs=False, config={'displaylogo': False})}</div>")
    for b in budgets:
        summary = closed[b]["summary"]
        base = summary["baseline"]
        rows = []
        for name, m in summary["methods"].items():
            vs = m.get("vs_baseline")
            vs_all = m.get("vs_baseline_finished_by_all")
            vs_text = "–" if not vs else f"{vs['percent']:+.1f}% [{vs['low']:+.1f}, {vs['high']:+.1f}]"
            vs_all_text = "–" if not vs_all else f"{vs_all['percent']:+.1f}% [{vs_all['low']:+.1f}, {vs_all['high']:+.1f}]"
            finished = m.get("mean_cost_finished_by_all")
            rows.append(f"<tr><td>{_esc(name)}</td><td>{m['mean_cost']:.1f}</td><td class=ci>"
                        f"[{m['low']:.1f}, {m['high']:.1f}]</td><td>{m['success_rate']:.1%}</td>"
                        f"<td>{vs_text}</td><td>{_fmt(finished, '{:.1f}')}</td><td>{vs_all_text}</td></tr>")
        parts.append(f"<h3>N = {b}: {summary['runs']} runs, {summary['finished_by_all']} finished by every "
                     f"method</h3><table><tr><th>method</th><th>mean cost (all runs)</th><th>95% CI</th>"
                     f"<th>success</th><th>vs {_esc(base)}</th><th>mean cost (runs all finished)</th>"
                     f"<th>vs {_esc(base)} (runs all finished)</th></tr>{''.join(rows)}</table>")
    return "".join(parts)


def _new_actions(results: Mapping) -> str:
    rows = []
    for name, m in results["methods"].items():
        info = m.get("new_actions")
        if not info:
            continue
        picked = ", ".join(f"{_esc(a)}: {n}" for a, n in info["picked"].items())
        ok = info["success_when_picked"]
        rows.append(f"<tr><td>{_esc(name)}</td><td>{info['share_of_slots']:.1%}</td>"
                    f"<td>{info['lists_with_one']:.1%}</td><td>{_fmt(ok, '{:.1%}')}</td>"
                    f"<td style='text-align:left;white-space:normal'>{picked}</td></tr>")
    if not rows:
        return ""
    k = results["sizes"]["new_actions"]
    return (f"<h2>New actions without retraining</h2><p class=note>The library's last {k} actions "
            "were hidden from training. The methods below were trained on the others and then "
            "listed from the whole library, new actions included (Algorithm 2 scores actions by "
            "their features, so it needs no retraining); compare their curves with the same "
            "method trained without them.</p><table><tr><th>method</th><th>slots filled by new "
            "actions</th><th>lists with a new action</th><th>success of the new actions picked</th>"
            f"<th>picks per new action</th></tr>{''.join(rows)}</table>")


def _fmt(value, pattern: str) -> str:
    return "–" if value is None else pattern.format(value)


def _slot_table(results: Mapping, slot: int, colors: Mapping[str, str]) -> str:
    present = [k for k in METRICS if any(k in m["slots"] for m in results["methods"].values())]
    head = "".join(f"<th>{_esc(METRICS[k][0])} [95% CI]</th>" for k in present)
    rows = []
    for name, m in results["methods"].items():
        cells = []
        for metric in present:
            pattern = METRICS[metric][2]
            d = m["slots"].get(metric)
            if not d:
                cells.append("<td>–</td>")
                continue
            cells.append(f"<td>{_fmt(d['mean'][slot], pattern)} <span class=ci>"
                         f"[{_fmt(d['low'][slot], pattern)}, {_fmt(d['high'][slot], pattern)}]</span></td>")
        g = m["gap_to_oracle"]
        cells.append(f"<td>{_fmt(g['mean'][slot], '{:.3f}')} <span class=ci>"
                     f"[{_fmt(g['low'][slot], '{:.3f}')}, {_fmt(g['high'][slot], '{:.3f}')}]</span></td>")
        rows.append(f"<tr><td><span class=swatch style='background:{colors[name]}'></span>"
                    f"{_esc(name)}</td>{''.join(cells)}</tr>")
    return (f"<div class=scroll><table><tr><th>method</th>{head}<th>gap to oracle (f) [95% CI]</th></tr>"
            + "".join(rows) + "</table></div>")


def _timing_table(results: Mapping) -> str:
    rows = []
    for name, m in results["methods"].items():
        lat = m["predict_ms_per_query"]
        q = m.get("query_latency_ms")
        query = ("<td>–</td><td>–</td>" if not q or q["median"] is None
                 else f"<td>{q['median']:.1f}</td><td>{q['p90']:.1f}</td>")
        rows.append(f"<tr><td>{_esc(name)}</td><td>{_esc(m['kind'])}</td><td>{m['fit_s']:.3f}</td>"
                    f"<td>{lat['median']:.3f}</td><td>{lat['p90']:.3f}</td>{query}</tr>")
    ev = results.get("evaluation", {})
    per = ev.get("compute_s_per_action", {})
    summary = ""
    if ev:
        summary = (f"<p class=note>Evaluation: {ev.get('evaluated', 0)} environments evaluated, "
                   f"{ev.get('reused', 0)} reused from the store, {ev.get('wall_s', 0):.1f} s wall; "
                   f"compute per action median {1e3 * per.get('median', 0):.1f} ms, "
                   f"p90 {1e3 * per.get('p90', 0):.1f} ms, total {per.get('total', 0):.1f} s. "
                   f"Whole run {results.get('total_wall_s', 0):.1f} s.</p>")
    dagger = [(name, m["dagger"]) for name, m in results["methods"].items() if m.get("dagger")]
    if dagger:
        summary += ("<p class=note>DAgger rounds (each: roll the fitted method out from training "
                    "start/goal pairs, cost the library from the states it visited, refit on "
                    "everything so far): " + "; ".join(
                        f"{_esc(name)}: " + ", ".join(
                            f"round {r['round']} +{r['states_added']} states → {r['training_states']}"
                            f" ({r['rollout_s']:.0f} s rollout, {r['fit_s']:.0f} s fit)" for r in rounds)
                        for name, rounds in dagger) + ". The fit column is the last refit.</p>")
    return (summary + "<table><tr><th>method</th><th>kind</th><th>fit (s)</th>"
            "<th>predict per query, median (ms)</th><th>p90 (ms)</th><th>whole query, median (ms)</th>"
            "<th>p90 (ms)</th></tr>" + "".join(rows) + "</table><p class=note>A whole query: "
            "features + prediction + evaluating the listed actions in order until one succeeds "
            "(measured evaluation times; all N when none does).</p>")


def _library_table(results: Mapping) -> str:
    lib = results.get("library", {})
    if not lib:
        return ""
    rows = []
    labels = [("some_action_succeeds", "some library action succeeds", "{:.1%}"),
              ("best_single_action_success", "best single action's success rate", "{:.1%}"),
              ("most_frequent_best_share", "share of the most frequent best action", "{:.1%}")]
    for key, label, pattern in labels:
        rows.append(f"<tr><td>{_esc(label)}</td>" + "".join(
            f"<td>{pattern.format(lib[s][key])}</td>" for s in ("train", "test")) + "</tr>")
    for ref in lib["test"].get("references", {}):
        rows.append(f"<tr><td>reference <code>{_esc(ref)}</code> failure rate</td>" + "".join(
            f"<td>{lib[s]['references'][ref]['failure_rate']:.1%} "
            f"({lib[s]['references'][ref]['failures']}/{lib[s]['environments']})</td>"
            for s in ("train", "test")) + "</tr>")
    rows.append("<tr><td>most frequent best action / best single action</td>" + "".join(
        f"<td>{_esc(lib[s]['most_frequent_best_action'])} / {_esc(lib[s]['best_single_action'])}</td>"
        for s in ("train", "test")) + "</tr>")
    return ("<table><tr><th>library statistic</th><th>train</th><th>test</th></tr>"
            + "".join(rows) + "</table>")


def _headline(results: Mapping) -> str:
    methods = results["methods"]
    n = results["sizes"]["slots"]
    learned = [k for k, m in methods.items() if m["kind"].startswith("conseqopt") or m["kind"] == "scp"]
    cards = []
    for name in learned[:2] + [k for k, m in methods.items() if m["kind"] == "oracle"][:1]:
        s = methods[name]["slots"]
        fails = s.get("failures", {}).get("mean", [None] * n)[-1]
        cost = s["best_cost"]["mean"][-1]
        extra = f"{fails:.0f} failures, " if fails is not None else ""
        cards.append(f"<div class=card><div class=l>{_esc(name)} at N={n}</div><div class=v>"
                     f"{cost:.3g}</div><div class=d>{extra}mean best cost</div></div>")
    for ref, r in results.get("library", {}).get("test", {}).get("references", {}).items():
        cards.append(f"<div class=card><div class=l>reference {_esc(ref)}</div><div class=v>"
                     f"{r['mean_cost']:.3g}</div><div class=d>{r['failures']} failures, mean cost"
                     f"</div></div>")
    return "<div class=cards>" + "".join(cards) + "</div>"


def _assets(out_dir: Path, assets: Sequence[Mapping]) -> str:
    if not assets:
        return ""
    parts = []
    for section in sorted({a.get("section", "Domain") for a in assets}):
        items = []
        for a in assets:
            if a.get("section", "Domain") != section:
                continue
            caption = _esc(a.get("caption", ""))
            if a["kind"] == "image":
                items.append(f"<figure><img class=asset src='{_esc(a['path'])}' alt='{caption}'>"
                             f"<figcaption>{caption}</figcaption></figure>")
            elif a["kind"] == "recording":
                items.append(f"<figure><a href='{_esc(a['path'])}'>{_esc(a.get('title', a['path']))}</a>"
                             f"<figcaption>{caption} (meshcat recording; opens offline from disk)"
                             "</figcaption></figure>")
            elif a["kind"] == "html":
                items.append(f"<figure style='grid-column:1/-1'>{a['html']}<figcaption>{caption}"
                             "</figcaption></figure>")
        parts.append(f"<h2>{_esc(section)}</h2><div class=assets>{''.join(items)}</div>")
    return "".join(parts)


def render(results: Mapping, out_dir: Path, assets: Sequence[Mapping] = ()) -> str:
    names = list(results["methods"])
    colors = _colors(names)
    sc = results["scenario"]
    sizes = results["sizes"]
    n = sizes["slots"]
    figs = []
    has_failures = any("failures" in m["slots"] for m in results["methods"].values())
    if has_failures:
        figs.append(_curve_figure(results, "failures", colors, "Failures vs. slots", "failures"))
    figs.append(_curve_figure(results, "best_cost", colors, "Mean best cost vs. slots (failures charged "
                              "the penalty)", "mean best cost"))
    if any("cost_with_fallback" in m["slots"] for m in results["methods"].values()):
        figs.append(_curve_figure(results, "cost_with_fallback", colors, "Mean cost with the measured "
                                  "fallback (its compute + its result)", "mean cost"))
    figs.append(_curve_figure(results, "value", colors, "Objective f vs. slots", "f (higher is better)"))
    figs.append(_curve_figure(results, "regret", colors, "Per-slot regret", "regret"))
    figs.append(_curve_figure(results, "gap", colors, "Gap to the oracle (f)", "oracle f − method f",
                              source="gap"))
    slots_to_show = sorted({0, n - 1} | ({1} if n > 2 else set()))
    tables = "".join(f"<h3>k = {k + 1}</h3>{_slot_table(results, k, colors)}" for k in slots_to_show)
    more = [k for k in range(n) if k not in slots_to_show]
    if more:
        tables += ("<details><summary>tables for every other slot</summary>"
                   + "".join(f"<h3>k = {k + 1}</h3>{_slot_table(results, k, colors)}" for k in more)
                   + "</details>")
    objective = results.get("objective", {})
    settings = json.dumps(sc.get("settings", {}), indent=1)
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    body = f"""
<main>
<h1>{_esc(sc['name'])}</h1>
<p class=sub>{_esc(sc.get('description') or '')}</p>
<p class=sub>domain <b>{_esc(sc['domain'])}</b> · {sizes['train']} train / {sizes['test']} test
environments · library of {sizes['n_actions']} actions · N = {n} slots · objective
<code>{_esc(objective.get('kind'))}</code> (normalizer {_esc(objective.get('normalizer'))}) ·
seed {sc['random_seed']} · scenario hash <code>{_esc(sc['hash'][:12])}</code> · toolbox
{_esc(results['code_version'].get('toolbox'))} ({_esc(results['code_version'].get('git'))}) · {when}</p>
{_headline(results)}
<h2>Results per slot</h2>
<p class=note>Each curve is the mean over the {sizes['test']} test environments after trying the
first k actions of each method's list; bands are 95% bootstrap confidence intervals. The oracle
builds the greedy list on each test environment's true outcomes: no learner can beat it.</p>
<p class=note>{_legend(colors, results)}</p>
<div class=grid>{''.join(f'<div class=fig>{f}</div>' for f in figs)}</div>
<div class=fig style='margin-top:14px'>{_anytime_figure(results, colors)}</div>
<p class=note>Each point is a budget k: the list's first k actions are tried in order until one
succeeds. The dashed grey lines try the whole library in a fixed order; hover for the measured
compute seconds per query.</p>
{_new_actions(results)}
{_closed_loop(results, colors)}
<h2>Tables</h2>{tables}
<h2>Library</h2>{_library_table(results)}
<h2>Timings</h2>{_timing_table(results)}
{_assets(out_dir, assets)}
<h2>Scenario</h2>
<details><summary>settings as run</summary><pre>{_esc(settings)}</pre></details>
</main>"""
    return (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{_esc(sc['name'])} · "
            f"toolbox report</title><meta name=viewport content='width=device-width,initial-scale=1'>"
            f"<style>{CSS}</style><script type='text/javascript'>{get_plotlyjs()}</script></head>"
            f"<body>{body}</body></html>")


def write_report(out_dir: str | Path, results: Mapping) -> Path:
    """Write ``index.html`` beside ``results.json`` (with the domain's ``results["assets"]``)."""
    out_dir = Path(out_dir)
    path = out_dir / "index.html"
    atomic_write_text(path, render(results, out_dir, results.get("assets", ())))
    return path
