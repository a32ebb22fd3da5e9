"""The HTML report: one self-contained file (plotly.js inlined once, no CDN, no fonts).

The first screen answers the run's question (:mod:`~toolbox.report.summary`): did the learned
lists beat the best fixed list and the baselines, by how much, with what confidence, at what
N. Then the paper beside us when the scenario names one (:mod:`~toolbox.report.paper`), the
closed loop if the domain has one (:mod:`~toolbox.report.closed_loop`), figures in
the style of the paper's Figure 3 (:mod:`~toolbox.report.plots`) under one legend that shows
or hides a method on every figure, the pictures and meshcat recordings a domain provides
(``results["assets"]``), and per-slot tables with CIs, library statistics and timings
(:mod:`~toolbox.report.tables`).
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from plotly.offline import get_plotlyjs

from toolbox.files import atomic_write_text
from toolbox.report.closed_loop import closed_loop_colours, closed_loop_section
from toolbox.report.headline import headline_section
from toolbox.report.plots import (DOTTED_ROLES, anytime_figure, method_colours, role, shown_methods,
                                  slot_figures)
from toolbox.report.context import headroom_section, selection_section
from toolbox.report.paper import paper_section
from toolbox.report.tables import esc
from toolbox.report.tables import (library_table, new_actions_section, secondary_table, slot_tables,
                                   timing_table)
from toolbox.report.wording import closed_loop_info

CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:0;color:#1d2327;background:#f6f7f9}
main{max-width:1180px;margin:0 auto;padding:18px 28px 60px}
h1{font-size:24px;margin:0 0 2px} h2{font-size:19px;margin:30px 0 10px;border-bottom:1px solid #dde1e6;padding-bottom:4px}
h3{font-size:15px;margin:18px 0 6px}
.sub{color:#5b6670;margin:0 0 8px;font-size:13px}
.headline{background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:10px 16px;margin:10px 0}
.headline h2{margin:0 0 6px;border:0;padding:0}
.headline p{margin:4px 0;font-size:14px;max-width:1100px}
.headline table{font-size:12.5px;margin-bottom:4px} .headline th{white-space:normal}
.headline th,.headline td{padding:3px 6px}
.warn{color:#a3211b;font-weight:600}
table.paper td,table.paper th{white-space:normal;text-align:left;vertical-align:top;max-width:330px}
.better{color:#17692b;font-weight:600} .worse{color:#a3211b;font-weight:600} .same{color:#5b6670}
table{border-collapse:collapse;background:#fff;font-size:13px;margin:6px 0 12px;width:100%}
th,td{border:1px solid #dde1e6;padding:4px 8px;text-align:right;white-space:nowrap}
th.budget{text-align:center}
th{background:#eef1f4;font-weight:600} td:first-child,th:first-child{text-align:left}
tr.fixed td{background:#f3f6fa}
.ci{color:#5b6670;font-size:11px}
.scroll{overflow-x:auto}
.grid{display:grid;grid-template-columns:1fr 1fr;gap:14px}
.fig{background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:4px}
.figtitle{font-size:14px;font-weight:600;padding:6px 10px 0}
.note{font-size:13px;color:#3c454d;max-width:900px}
.legend{position:sticky;top:0;z-index:5;background:#f6f7f9ee;padding:6px 0;font-size:13px}
.legend .item{cursor:pointer;margin-right:14px;white-space:nowrap;user-select:none}
.legend .item.off{opacity:.4;text-decoration:line-through}
.swatch{display:inline-block;width:10px;height:10px;border-radius:2px;margin-right:6px}
img.asset{max-width:100%;border:1px solid #dde1e6;border-radius:6px;background:#fff}
.assets{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:14px}
.assets figure{margin:0;background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:8px}
figcaption{font-size:12px;color:#5b6670;margin-top:4px}
figcaption .key{margin-right:10px;white-space:nowrap}
code{background:#eef1f4;padding:1px 4px;border-radius:3px}
details{margin:8px 0} summary{cursor:pointer;color:#1f5fa8}
pre{background:#fff;border:1px solid #dde1e6;padding:8px;overflow:auto;font-size:12px}
"""

TOGGLE_JS = """
function toolboxToggle(item){
  var off = item.classList.toggle('off'), name = item.getAttribute('data-method');
  document.querySelectorAll('.js-plotly-plot').forEach(function(div){
    var idx = [];
    (div.data || []).forEach(function(t, i){ if (t.legendgroup === name) idx.push(i); });
    if (idx.length) Plotly.restyle(div, {visible: off ? 'legendonly' : true}, idx);
  });
}
"""


def _swatch(color: str, dotted: bool) -> str:
    style = f"background:{color}" if not dotted else f"border:2px dotted {color};width:8px;height:8px"
    return f"<span class=swatch style='{style}'></span>"


def _legend(results: Mapping, colors: Mapping[str, str]) -> str:
    """One legend for every figure: click a method to show or hide it everywhere."""
    info = closed_loop_info(results)
    shown = shown_methods(results)
    items = []
    for name, color in colors.items():
        method = results["methods"].get(name)
        dotted = role(method) in DOTTED_ROLES if method else name in info["dotted"]
        label = name if method else info["display_names"].get(name, name)
        off = "" if name in shown else " off"
        items.append(f"<span class='item{off}' data-method='{esc(name)}' onclick='toolboxToggle(this)' "
                     f"title='show or hide on every figure'>{_swatch(color, dotted)}{esc(label)}</span>")
    return ("<div class=legend>" + " ".join(items) + " <span class=ci>(click a name to show or hide "
            "it on every figure; greyed names start hidden)</span></div>")


def _legend_keys(legend: Sequence[Mapping]) -> str:
    return "".join(f"<span class=key>{_swatch(k['colour'], False)}{esc(k['label'])}</span>" for k in legend)


def _assets(assets: Sequence[Mapping]) -> str:
    if not assets:
        return ""
    parts = []
    for section in sorted({a.get("section", "Domain") for a in assets}):
        items = []
        for a in assets:
            if a.get("section", "Domain") != section:
                continue
            caption = esc(a.get("caption", ""))
            keys = _legend_keys(a.get("legend") or ())
            keys = f"<br>{keys}" if keys else ""
            if a["kind"] == "image":
                items.append(f"<figure><img class=asset src='{esc(a['path'])}' alt='{caption}'>"
                             f"<figcaption>{caption}{keys}</figcaption></figure>")
            elif a["kind"] == "recording":
                items.append(f"<figure><a href='{esc(a['path'])}'>{esc(a.get('title', a['path']))}</a>"
                             f"<figcaption>{caption} (meshcat recording; opens offline from disk)"
                             f"{keys}</figcaption></figure>")
            elif a["kind"] == "html":
                items.append(f"<figure style='grid-column:1/-1'>{a['html']}<figcaption>{caption}"
                             "</figcaption></figure>")
        parts.append(f"<h2>{esc(section)}</h2><div class=assets>{''.join(items)}</div>")
    return "".join(parts)


def run_date(results: Mapping, out_dir: Path | None) -> str:
    """When the run wrote its results: ``results["run_date"]`` (ISO 8601), else the time
    results.json was last written; empty if neither is known."""
    stamp = results.get("run_date")
    when = None
    if isinstance(stamp, str):
        try:
            when = _dt.datetime.fromisoformat(stamp)
        except ValueError:
            return stamp
    elif out_dir is not None and (Path(out_dir) / "results.json").exists():
        when = _dt.datetime.fromtimestamp((Path(out_dir) / "results.json").stat().st_mtime, _dt.timezone.utc)
    if when is None:
        return ""
    if when.tzinfo is not None:
        when = when.astimezone(_dt.timezone.utc)
    return when.strftime("%Y-%m-%d %H:%M UTC")


def _header(results: Mapping, out_dir: Path | None, rerendered: Mapping | None = None) -> str:
    sc, sizes = results["scenario"], results["sizes"]
    objective = results.get("objective", {})
    normalizer = objective.get("normalizer")
    normalizer = "" if normalizer is None else f" (normalizer {normalizer:.4g})"
    when = run_date(results, out_dir)
    return (f"<h1>{esc(sc['name'])}</h1><p class=sub>{esc(sc.get('description') or '')}</p>"
            f"<p class=sub>domain <b>{esc(sc['domain'])}</b> · {sizes['train']} train / {sizes['test']} test "
            f"environments · library of {sizes['n_actions']} actions · N = {sizes['slots']} slots · objective "
            f"<code>{esc(objective.get('kind'))}</code>{esc(normalizer)} · seed {sc['random_seed']} · "
            f"scenario hash <code>{esc(sc['hash'][:12])}</code> · toolbox "
            f"{esc(results['code_version'].get('toolbox'))} ({esc(results['code_version'].get('git'))})"
            + (f" · run {esc(when)}" if when else "") + "</p>"
            + ("" if not rerendered else
               f"<p class=sub>This page was re-rendered from the run's results.json on {esc(rerendered['date'])} "
               f"by toolbox {esc(rerendered['code'].get('toolbox'))} ({esc(rerendered['code'].get('git'))}); "
               "the numbers are the run's own, the words and tables today's.</p>"))


def render(results: Mapping, out_dir: Path | None = None, assets: Sequence[Mapping] = (),
           rerendered: Mapping | None = None) -> str:
    """The report page. ``rerendered`` (``{"date", "code"}``) says the page was made again from
    a finished run's results.json, when and by which code."""
    colors = method_colours(list(results["methods"]))
    colors.update({k: v for k, v in closed_loop_colours(results, colors).items() if k not in colors})
    sizes = results["sizes"]
    figs = slot_figures(results, colors)
    settings = json.dumps(results["scenario"].get("settings", {}), indent=1)
    closed = closed_loop_section(results, colors)
    per_slot = f"""
<h2>Results per slot{' (one state at a time, offline)' if closed else ''}</h2>
<p class=note>Each curve is the mean over the {sizes['test']} test environments after trying the
first k actions of each method's list; bands are 95% bootstrap confidence intervals. The oracle
builds the greedy list on each test environment's true outcomes: no learner can beat it.</p>
<div class=grid>{''.join(f'<div class=fig>{f}</div>' for f in figs)}</div>
<div class=fig style='margin-top:14px'>{anytime_figure(results, colors)}</div>
<p class=note>Each point is a budget k: the list's first k actions are tried in order until one
succeeds. The dashed grey lines (named in the figure) try the whole library in a fixed order;
hover for the measured compute seconds per query.</p>"""
    body = f"""
<main>
{_header(results, out_dir, rerendered)}
{headline_section(results, colors)}
{paper_section(results)}
{_legend(results, colors)}
{closed}
{per_slot}
{secondary_table(results, colors)}
{new_actions_section(results)}
{headroom_section(results)}
{selection_section(results)}
{_assets(assets)}
<h2>Tables</h2>{slot_tables(results, colors)}
<h2>Library</h2>{library_table(results)}
<h2>Timings</h2>{timing_table(results)}
<h2>Scenario</h2>
<details><summary>settings as run</summary><pre>{esc(settings)}</pre></details>
</main>"""
    name = esc(results["scenario"]["name"])
    return (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{name} · "
            f"toolbox report</title><meta name=viewport content='width=device-width,initial-scale=1'>"
            f"<style>{CSS}</style><script type='text/javascript'>{get_plotlyjs()}</script>"
            f"<script type='text/javascript'>{TOGGLE_JS}</script></head>"
            f"<body>{body}</body></html>")


def write_report(out_dir: str | Path, results: Mapping, rerendered: Mapping | None = None) -> Path:
    """Write ``index.html`` beside ``results.json`` (with the domain's ``results["assets"]``)."""
    out_dir = Path(out_dir)
    path = out_dir / "index.html"
    atomic_write_text(path, render(results, out_dir, results.get("assets", ()), rerendered))
    return path
