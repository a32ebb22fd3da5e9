"""The headline of a run: did the learned lists beat the best fixed list (static greedy) and
the baselines, by how much, with what confidence, at what N, in the run's own metric.

Domains that act (``results["closed_loop"]``) are judged by the closed loop: mean cost per run
at every budget N against the domain's baseline and against the fixed list, paired over the
same runs. The others by failures and mean best cost at N, paired per test environment
(``results["versus_fixed_list"]``, when the results carry it). :func:`headline` is the plain
data, :func:`toolbox.report.terminal.terminal_summary` the lines ``python -m toolbox.run`` prints; the report renders
the same data (:func:`toolbox.report.html.render`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from toolbox.comparisons import MIN_GROUPS
from toolbox.report.plots import role
from toolbox.report.wording import closed_loop_info, cost_wording

RESAMPLES = 2000


def fixed_list(results: Mapping) -> str | None:
    """The name of the best fixed list (the static greedy method), if the run has one."""
    named = (results.get("versus_fixed_list") or {}).get("fixed_list")
    if isinstance(named, str) and named in (results.get("methods") or {}):
        return named
    return next((n for n, m in (results.get("methods") or {}).items() if m["kind"] == "static_greedy"), None)


def paired_versus_fixed(results: Mapping) -> dict[str, Mapping]:
    """``{method: {"failures"|"best_cost"|"value": {"mean", "low", "high"}}}``: method minus
    the fixed list per slot, paired per environment (empty if the results do not carry it)."""
    data = results.get("versus_fixed_list") or {}
    methods = data.get("methods") if isinstance(data.get("methods"), Mapping) else data
    return {k: v for k, v in methods.items() if k in results["methods"] and isinstance(v, Mapping)}


def verdict(low: float, high: float, lower_is_better: bool = True) -> str:
    """``better``, ``worse`` or ``no measurable difference`` from a CI of a difference."""
    if high < 0:
        return "better" if lower_is_better else "worse"
    if low > 0:
        return "worse" if lower_is_better else "better"
    return "no measurable difference"


def number(value: float | None) -> str:
    """Three significant figures, without exponents for the sizes a report shows."""
    if value is None:
        return "–"
    magnitude = abs(value)
    return f"{value:.0f}" if magnitude >= 100 else f"{value:.1f}" if magnitude >= 10 else f"{value:.2f}"


def signed(value: float, unit: str = "") -> str:
    return ("+" if value >= 0 else "") + number(value) + unit


def _ordered(results: Mapping, fixed: str | None) -> list[str]:
    methods = results["methods"]
    rank = {"learned": 0, "baseline": 2, "reference": 3, "oracle": 4}
    return sorted(methods, key=lambda n: (1 if n == fixed else rank.get(role(methods[n]), 2),
                                          list(methods).index(n)))


def offline_headline(results: Mapping) -> dict:
    """Per method at k = N: failures and mean best cost (with CIs), and the paired differences
    against the fixed list when the results carry them."""
    n = results["sizes"]["slots"]
    fixed = fixed_list(results)
    paired = paired_versus_fixed(results)
    rows = []
    for name in _ordered(results, fixed):
        m = results["methods"][name]
        slots = m["slots"]
        row = {"method": name, "role": role(m), "fixed": name == fixed}
        for key in ("failures", "best_cost"):
            d = slots.get(key)
            row[key] = None if not d or d["mean"][-1] is None else {
                "mean": d["mean"][-1], "low": d["low"][-1], "high": d["high"][-1]}
            diff = (paired.get(name) or {}).get(key)
            row[f"{key}_vs_fixed"] = None if not diff else {
                "mean": diff["mean"][-1], "low": diff["low"][-1], "high": diff["high"][-1],
                "verdict": verdict(diff["low"][-1], diff["high"][-1])}
            grouped = (diff or {}).get("groups_resampled")
            if grouped and len((paired.get(name) or {}).get("by_group") or {}) >= MIN_GROUPS:
                # a CI that resamples whole groups (scene families, maps), over enough groups
                row[f"{key}_vs_fixed"]["groups"] = {"low": grouped["low"][-1], "high": grouped["high"][-1],
                                                    "verdict": verdict(grouped["low"][-1], grouped["high"][-1])}
        rows.append(row)
    learned = [r for r in rows if r["role"] == "learned" and r["best_cost"]]
    best = min(learned, key=lambda r: ((r["failures"] or {}).get("mean", 0), r["best_cost"]["mean"]),
               default=None)
    return {"n": n, "environments": results["sizes"]["test"], "fixed": fixed,
            "paired": bool(paired), "rows": rows, "best": best and best["method"]}


def _paired_percent(a: np.ndarray, b: np.ndarray) -> dict:
    """(mean a − mean b) / mean b in percent, with a paired bootstrap 95% CI over runs."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), size=(RESAMPLES, len(a)))
    boot = 100 * (a[idx].mean(axis=1) - b[idx].mean(axis=1)) / b[idx].mean(axis=1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return {"percent": float(100 * (a.mean() - b.mean()) / b.mean()), "low": float(low), "high": float(high)}


def closed_loop_headline(results: Mapping) -> list[dict]:
    """Per budget N: every method's mean cost per run, success rate, and paired differences
    (percent) against the domain's baseline and against the fixed list."""
    closed = results.get("closed_loop") or {}
    info = closed_loop_info(results)
    fixed = fixed_list(results)
    out = []
    for budget in sorted(closed, key=int):
        summary = closed[budget]["summary"]
        runs = closed[budget].get("runs") or []
        cost = {m: np.array([r["results"][m]["traversal_cost"] for r in runs], dtype=float)
                for m in summary["methods"] if runs and all(m in r["results"] for r in runs)}
        rows = []
        for name, m in summary["methods"].items():
            vs_fixed = m.get("vs_fixed_list")
            if vs_fixed is None and fixed in cost and name in cost and name != fixed:
                vs_fixed = _paired_percent(cost[name], cost[fixed])
            method = (results.get("methods") or {}).get(name)
            rows.append({"method": name, "label": info["display_names"].get(name, name),
                         "role": role(method) if method else "builtin",
                         "baseline": name == summary["baseline"], "fixed": name == fixed,
                         "mean": m["mean_cost"], "low": m["low"], "high": m["high"],
                         "success_rate": m.get("success_rate"), "vs_baseline": m.get("vs_baseline"),
                         "vs_fixed": vs_fixed if name != fixed else None})
        learned = [r for r in rows if r["role"] == "learned"]
        best = min(learned, key=lambda r: r["mean"], default=None)
        out.append({"n": int(budget), "runs": summary["runs"], "baseline": summary["baseline"],
                    "baseline_label": info["display_names"].get(summary["baseline"], summary["baseline"]),
                    "fixed": fixed, "rows": rows, "best": best and best["method"]})
    return out


def headline(results: Mapping) -> dict:
    """Everything the first screen of a report and the end of a run say (plain data)."""
    return {"offline": offline_headline(results), "closed_loop": closed_loop_headline(results),
            "wording": cost_wording(results), "closed_loop_info": closed_loop_info(results)}


def rate_text(rate: float | None) -> str:
    return "–" if rate is None else f"{rate:.1%}"


def percent_text(d: Mapping | None) -> str:
    return "–" if not d else f"{d['percent']:+.1f}% [{d['low']:+.1f}, {d['high']:+.1f}]"


def _tally(rows: list[dict], key: str, against: str) -> str:
    """``k of n learned lists are better than <against> with confidence``."""
    learned = [r for r in rows if r["role"] == "learned" and r.get(key)]
    if not learned:
        return ""
    better = sum(verdict(r[key]["low"], r[key]["high"]) == "better" for r in learned)
    return f"{better} of {len(learned)} learned lists beat {against} with confidence"


def closed_loop_sentences(results: Mapping) -> list[str]:
    """One sentence per budget N: the best learned list against the baseline and the fixed list."""
    info = closed_loop_info(results)
    sentences = []
    for b in closed_loop_headline(results):
        rows = {r["method"]: r for r in b["rows"]}
        best = rows.get(b["best"])
        if best is None:
            continue
        text = (f"N = {b['n']}: {best['label']}, the best learned list, has a mean {info['metric']} of "
                f"{number(best['mean'])} per run"
                + ("" if best["success_rate"] is None else f" (success in {best['success_rate']:.1%} of runs)"))
        parts = []
        if best["vs_baseline"]:
            vs = best["vs_baseline"]
            parts.append(f"{percent_text(vs)} against {b['baseline_label']} ({verdict(vs['low'], vs['high'])})")
        if best["vs_fixed"]:
            vs = best["vs_fixed"]
            parts.append(f"{percent_text(vs)} against the fixed list, {b['fixed']} "
                         f"({verdict(vs['low'], vs['high'])})")
        tallies = [t for t in (_tally(b["rows"], "vs_baseline", b["baseline_label"]),
                               _tally(b["rows"], "vs_fixed", "the fixed list")) if t]
        sentences.append(text + (": " + " and ".join(parts) if parts else "") + "."
                         + (f" {'; '.join(tallies)}." if tallies else ""))
    return sentences


def offline_sentences(results: Mapping) -> list[str]:
    """The best learned list against the fixed list and the references at N (no closed loop)."""
    h = offline_headline(results)
    rows = {r["method"]: r for r in h["rows"]}
    best = rows.get(h["best"])
    if best is None:
        return []
    w = cost_wording(results)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""

    def outcome(r: dict) -> str:
        count = r["failures"]["mean"] if r["failures"] else None
        fails = "" if count is None else f"{count:.0f} failure{'' if round(count) == 1 else 's'}, "
        return f"{fails}mean {w['cost_label']} {number(r['best_cost']['mean'])}{unit}"

    text = (f"At N = {h['n']} (the first N actions of each list, {h['environments']} test environments), "
            f"{best['method']}, the best learned list: {outcome(best)}")
    fixed = rows.get(h["fixed"])
    sentences = []
    if fixed is not None:
        text += f"; the best fixed list, {fixed['method']}: {outcome(fixed)}"
        diffs = [(k, best[f"{k}_vs_fixed"]) for k in ("failures", "best_cost") if best[f"{k}_vs_fixed"]]
        if diffs:
            text += ". Paired difference: " + ", ".join(
                f"{'failures' if k == 'failures' else w['cost_label']} {difference_text(d, k, unit)} "
                f"({d['verdict']})" for k, d in diffs)
            tallies = [t for k in ("failures", "best_cost") if (t := _tally(
                [{**r, "d": r[f"{k}_vs_fixed"]} for r in h["rows"]], "d",
                f"the fixed list on {'failures' if k == 'failures' else w['cost_label']}"))]
            sentences.append("; ".join(tallies) + "." if tallies else "")
        else:
            text += " (these results carry no paired differences: compare the 95% CIs in the table)"
    references = [r for r in h["rows"] if r["role"] == "reference" and r["best_cost"]]
    if references:
        text += ". References: " + "; ".join(f"{r['method']}: {outcome(r)}" for r in references)
    return [text + "."] + [s for s in sentences if s]


def difference_text(d: Mapping, key: str, unit: str) -> str:
    """A paired difference with its CI (and the CI resampling whole groups, if known): failure
    counts as integers, costs with their unit."""
    ci = (lambda v: f"{v:+.0f}") if key == "failures" else signed
    text = f"{ci(d['mean'])}{'' if key == 'failures' else unit} [{ci(d['low'])}, {ci(d['high'])}]"
    if d.get("groups"):
        text += f" (resampling whole groups: [{ci(d['groups']['low'])}, {ci(d['groups']['high'])}])"
    return text
