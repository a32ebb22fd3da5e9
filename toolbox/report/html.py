"""The HTML report: one self-contained file (plotly.js inlined once, no CDN, no fonts).

Figures in the style of the paper's Figure 3 (failures and mean cost vs. slots, one line
per method with its 95% CI band; :mod:`~toolbox.report.plots`), per-slot tables with CIs,
regret, the gap to the oracle, timings, library statistics (:mod:`~toolbox.report.tables`),
the closed loop if the domain has one (:mod:`~toolbox.report.closed_loop`), and the pictures
and meshcat recordings a domain provides (``results["assets"]``).
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from plotly.offline import get_plotlyjs

from toolbox.files import atomic_write_text
from toolbox.report.closed_loop import closed_loop_section
from toolbox.report.plots import DOTTED_ROLES, anytime_figure, method_colours, role, slot_figures
from toolbox.report.tables import esc
from toolbox.report.tables import library_table, new_actions_section, slot_tables, timing_table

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


def _legend(colors: Mapping[str, str], results: Mapping) -> str:
    items = []
    for name, color in colors.items():
        dotted = role(results["methods"][name]) in DOTTED_ROLES
        style = f"background:{color}" if not dotted else f"border:2px dotted {color};width:8px;height:8px"
        items.append(f"<span style='margin-right:14px;white-space:nowrap'><span class=swatch "
                     f"style='{style}'></span>{esc(name)}</span>")
    return " ".join(items)


def _headline(results: Mapping) -> str:
    methods = results["methods"]
    n = results["sizes"]["slots"]
    learned = [k for k, m in methods.items() if role(m) == "learned"]
    cards = []
    for name in learned[:2] + [k for k, m in methods.items() if role(m) == "oracle"][:1]:
        s = methods[name]["slots"]
        fails = s.get("failures", {}).get("mean", [None] * n)[-1]
        cost = s["best_cost"]["mean"][-1]
        extra = f"{fails:.0f} failures, " if fails is not None else ""
        cards.append(f"<div class=card><div class=l>{esc(name)} at N={n}</div><div class=v>"
                     f"{cost:.3g}</div><div class=d>{extra}mean best cost</div></div>")
    for ref, r in results.get("library", {}).get("test", {}).get("references", {}).items():
        cards.append(f"<div class=card><div class=l>reference {esc(ref)}</div><div class=v>"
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
            caption = esc(a.get("caption", ""))
            if a["kind"] == "image":
                items.append(f"<figure><img class=asset src='{esc(a['path'])}' alt='{caption}'>"
                             f"<figcaption>{caption}</figcaption></figure>")
            elif a["kind"] == "recording":
                items.append(f"<figure><a href='{esc(a['path'])}'>{esc(a.get('title', a['path']))}</a>"
                             f"<figcaption>{caption} (meshcat recording; opens offline from disk)"
                             "</figcaption></figure>")
            elif a["kind"] == "html":
                items.append(f"<figure style='grid-column:1/-1'>{a['html']}<figcaption>{caption}"
                             "</figcaption></figure>")
        parts.append(f"<h2>{esc(section)}</h2><div class=assets>{''.join(items)}</div>")
    return "".join(parts)


def render(results: Mapping, out_dir: Path, assets: Sequence[Mapping] = ()) -> str:
    names = list(results["methods"])
    colors = method_colours(names)
    sc = results["scenario"]
    sizes = results["sizes"]
    n = sizes["slots"]
    figs = slot_figures(results, colors)
    tables = slot_tables(results, colors)
    objective = results.get("objective", {})
    settings = json.dumps(sc.get("settings", {}), indent=1)
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    body = f"""
<main>
<h1>{esc(sc['name'])}</h1>
<p class=sub>{esc(sc.get('description') or '')}</p>
<p class=sub>domain <b>{esc(sc['domain'])}</b> · {sizes['train']} train / {sizes['test']} test
environments · library of {sizes['n_actions']} actions · N = {n} slots · objective
<code>{esc(objective.get('kind'))}</code> (normalizer {esc(objective.get('normalizer'))}) ·
seed {sc['random_seed']} · scenario hash <code>{esc(sc['hash'][:12])}</code> · toolbox
{esc(results['code_version'].get('toolbox'))} ({esc(results['code_version'].get('git'))}) · {when}</p>
{_headline(results)}
<h2>Results per slot</h2>
<p class=note>Each curve is the mean over the {sizes['test']} test environments after trying the
first k actions of each method's list; bands are 95% bootstrap confidence intervals. The oracle
builds the greedy list on each test environment's true outcomes: no learner can beat it.</p>
<p class=note>{_legend(colors, results)}</p>
<div class=grid>{''.join(f'<div class=fig>{f}</div>' for f in figs)}</div>
<div class=fig style='margin-top:14px'>{anytime_figure(results, colors)}</div>
<p class=note>Each point is a budget k: the list's first k actions are tried in order until one
succeeds. The dashed grey lines try the whole library in a fixed order; hover for the measured
compute seconds per query.</p>
{new_actions_section(results)}
{closed_loop_section(results, colors)}
<h2>Tables</h2>{tables}
<h2>Library</h2>{library_table(results)}
<h2>Timings</h2>{timing_table(results)}
{_assets(out_dir, assets)}
<h2>Scenario</h2>
<details><summary>settings as run</summary><pre>{esc(settings)}</pre></details>
</main>"""
    return (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{esc(sc['name'])} · "
            f"toolbox report</title><meta name=viewport content='width=device-width,initial-scale=1'>"
            f"<style>{CSS}</style><script type='text/javascript'>{get_plotlyjs()}</script></head>"
            f"<body>{body}</body></html>")


def write_report(out_dir: str | Path, results: Mapping) -> Path:
    """Write ``index.html`` beside ``results.json`` (with the domain's ``results["assets"]``)."""
    out_dir = Path(out_dir)
    path = out_dir / "index.html"
    atomic_write_text(path, render(results, out_dir, results.get("assets", ())))
    return path
