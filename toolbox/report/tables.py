"""The report's HTML tables: per-slot metrics with CIs, new actions, timings, the library."""

from __future__ import annotations

import html
from collections.abc import Mapping

from toolbox.report.wording import cost_wording

METRICS = {
    "failures": ("Failures", "environments with no success in the first k", "{:.0f}"),
    "best_cost": ("Mean best cost", "mean over environments of the cheapest of the first k", "{:.3g}"),
    "value": ("Objective f", "mean objective of the first k (higher is better)", "{:.3f}"),
    "regret": ("Regret at slot k", "best available marginal gain minus the one achieved", "{:.3f}"),
    "cost_with_fallback": ("Cost with fallback", "failed lists charged the fallback's measured time", "{:.3g}"),
}


def esc(text) -> str:
    return html.escape(str(text))


def fmt(value, pattern: str) -> str:
    return "–" if value is None else pattern.format(value)


def slot_table(results: Mapping, slot: int, colors: Mapping[str, str]) -> str:
    """Every method's metrics after the first ``slot + 1`` actions, with 95% CIs."""
    present = [k for k in METRICS if any(k in m["slots"] for m in results["methods"].values())]
    axis = cost_wording(results)["axis"]
    names = {**{k: v[0] for k, v in METRICS.items()}, "best_cost": axis[0].upper() + axis[1:]}
    head = "".join(f"<th>{esc(names[k])} [95% CI]</th>" for k in present)
    rows = []
    for name, m in results["methods"].items():
        cells = []
        for metric in present:
            pattern = METRICS[metric][2]
            d = m["slots"].get(metric)
            if not d:
                cells.append("<td>–</td>")
                continue
            cells.append(f"<td>{fmt(d['mean'][slot], pattern)} <span class=ci>"
                         f"[{fmt(d['low'][slot], pattern)}, {fmt(d['high'][slot], pattern)}]</span></td>")
        g = m["gap_to_oracle"]
        cells.append(f"<td>{fmt(g['mean'][slot], '{:.3f}')} <span class=ci>"
                     f"[{fmt(g['low'][slot], '{:.3f}')}, {fmt(g['high'][slot], '{:.3f}')}]</span></td>")
        rows.append(f"<tr><td><span class=swatch style='background:{colors[name]}'></span>"
                    f"{esc(name)}</td>{''.join(cells)}</tr>")
    return (f"<div class=scroll><table><tr><th>method</th>{head}<th>gap to oracle (f) [95% CI]</th></tr>"
            + "".join(rows) + "</table></div>")


def slot_tables(results: Mapping, colors: Mapping[str, str]) -> str:
    """Tables at k = 1, 2 and N, the other slots folded away."""
    n = results["sizes"]["slots"]
    slots_to_show = sorted({0, n - 1} | ({1} if n > 2 else set()))
    tables = "".join(f"<h3>k = {k + 1}</h3>{slot_table(results, k, colors)}" for k in slots_to_show)
    more = [k for k in range(n) if k not in slots_to_show]
    if more:
        tables += ("<details><summary>tables for every other slot</summary>"
                   + "".join(f"<h3>k = {k + 1}</h3>{slot_table(results, k, colors)}" for k in more)
                   + "</details>")
    return tables


def new_actions_section(results: Mapping) -> str:
    """How methods trained without the library's last actions used them (if any were hidden)."""
    rows = []
    for name, m in results["methods"].items():
        info = m.get("new_actions")
        if not info:
            continue
        picked = ", ".join(f"{esc(a)}: {n}" for a, n in info["picked"].items())
        ok = info["success_when_picked"]
        rows.append(f"<tr><td>{esc(name)}</td><td>{info['share_of_slots']:.1%}</td>"
                    f"<td>{info['lists_with_one']:.1%}</td><td>{fmt(ok, '{:.1%}')}</td>"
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


def timing_table(results: Mapping) -> str:
    """Evaluation and fitting times, prediction and whole-query latencies, DAgger rounds."""
    rows = []
    for name, m in results["methods"].items():
        lat = m["predict_ms_per_query"]
        q = m.get("query_latency_ms")
        query = ("<td>–</td><td>–</td>" if not q or q["median"] is None
                 else f"<td>{q['median']:.1f}</td><td>{q['p90']:.1f}</td>")
        rows.append(f"<tr><td>{esc(name)}</td><td>{esc(m['kind'])}</td><td>{m['fit_s']:.3f}</td>"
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
                        f"{esc(name)}: " + ", ".join(
                            f"round {r['round']} +{r['states_added']} states → {r['training_states']}"
                            f" ({r['rollout_s']:.0f} s rollout, {r['fit_s']:.0f} s fit)" for r in rounds)
                        for name, rounds in dagger) + ". The fit column is the last refit.</p>")
    return (summary + "<table><tr><th>method</th><th>kind</th><th>fit (s)</th>"
            "<th>predict per query, median (ms)</th><th>p90 (ms)</th><th>whole query, median (ms)</th>"
            "<th>p90 (ms)</th></tr>" + "".join(rows) + "</table><p class=note>A whole query: "
            "features + prediction + evaluating the listed actions in order until one succeeds "
            "(measured evaluation times; all N when none does).</p>")


def library_table(results: Mapping) -> str:
    """Train and test statistics of the library and of the reference actions."""
    lib = results.get("library", {})
    if not lib:
        return ""
    rows = []
    labels = [("some_action_succeeds", "some library action succeeds", "{:.1%}"),
              ("best_single_action_success", "best single action's success rate", "{:.1%}"),
              ("most_frequent_best_share", "share of the most frequent best action", "{:.1%}")]
    for key, label, pattern in labels:
        rows.append(f"<tr><td>{esc(label)}</td>" + "".join(
            f"<td>{pattern.format(lib[s][key])}</td>" for s in ("train", "test")) + "</tr>")
    for ref in lib["test"].get("references", {}):
        rows.append(f"<tr><td>reference <code>{esc(ref)}</code> failure rate</td>" + "".join(
            f"<td>{lib[s]['references'][ref]['failure_rate']:.1%} "
            f"({lib[s]['references'][ref]['failures']}/{lib[s]['environments']})</td>"
            for s in ("train", "test")) + "</tr>")
    rows.append("<tr><td>most frequent best action / best single action</td>" + "".join(
        f"<td>{esc(lib[s]['most_frequent_best_action'])} / {esc(lib[s]['best_single_action'])}</td>"
        for s in ("train", "test")) + "</tr>")
    return ("<table><tr><th>library statistic</th><th>train</th><th>test</th></tr>"
            + "".join(rows) + "</table>")


def secondary_table(results: Mapping, colors: Mapping[str, str]) -> str:
    """The cost beside the domain's other measures of the executed action, at N (empty
    when the results carry none)."""
    labels = results.get("secondary_measures") or {}
    methods = {name: m for name, m in results["methods"].items() if m.get("secondary")}
    if not labels or not methods:
        return ""
    slot = results["sizes"]["slots"] - 1
    wording = cost_wording(results)
    unit = f" ({wording['cost_unit']})" if wording["cost_unit"] else ""
    columns = {"cost": f"{wording['cost_label']}{unit}, the cost", **labels}
    head = "".join(f"<th style='white-space:normal'>{esc(label)}</th>" for label in columns.values())
    rows = []
    for name, m in methods.items():
        n = m["secondary"]["cost"]["n"][slot]
        cells = [f"<td>{n}</td>"]
        for key in columns:
            d = m["secondary"].get(key)
            if not d or d["mean"][slot] is None:
                cells.append("<td>–</td>")
                continue
            fewer = f" n={d['n'][slot]}" if d["n"][slot] != n else ""
            cells.append(f"<td>{fmt(d['mean'][slot], '{:.3g}')}<br><span class=ci>[{fmt(d['low'][slot], '{:.3g}')}, "
                         f"{fmt(d['high'][slot], '{:.3g}')}]{fewer}</span></td>")
        rows.append(f"<tr><td><span class=swatch style='background:{colors.get(name, '#999')}'></span>"
                    f"{esc(name)}</td>{''.join(cells)}</tr>")
    k = slot + 1
    return (f"<h2>Execution time, other measures</h2><p class=note>At N = {k}: each list executes "
            f"the cheapest successful of its first {k} actions. Each column is the mean of one "
            "measure of that action, with a 95% bootstrap CI, over the test environments where "
            "the list succeeds (n; fewer where the measure is missing, as marked).</p>"
            f"<table><tr><th>method</th><th>n</th>{head}</tr>{''.join(rows)}</table>")
