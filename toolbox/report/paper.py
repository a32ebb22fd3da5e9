"""The paper beside us: a table of the paper's published figures next to ours, one plain
sentence per claim (reproduced, not reproduced, or not comparable, and why).

The claims are the scenario's ``report.paper`` block (:mod:`toolbox.scenario.claims`), as the
run recorded it in ``results["scenario"]["settings"]``; ``python -m toolbox.report DIR
--scenario FILE`` renders results that predate the block with FILE's (:func:`with_claims`).
Our side of every row is read from ``results.json`` here, never typed in. A claim's ``check``
holds with confidence when its quantity's 95% interval lies wholly on the claimed side of the
number, or of the other quantity's interval; a verdict written by a human that the check does
not support, or a quantity the results do not carry, is shown in the row as a warning and
listed by :func:`paper_rows` (``python -m toolbox.report`` prints them).
"""

from __future__ import annotations

import copy
import difflib
import math
from collections.abc import Mapping

from pydantic import ValidationError

from toolbox.scenario.claims import CLOSED_LOOP_METRICS, PAIRED_METRICS, OurQuantity, PaperComparison
from toolbox.report.summary import closed_loop_headline, number, paired_versus_fixed
from toolbox.report.tables import esc
from toolbox.report.wording import closed_loop_info, cost_wording, display_name

VERDICT_WORDS = {"reproduced": "Reproduced", "not_reproduced": "Not reproduced",
                 "not_comparable": "Not comparable"}
VERDICT_CLASS = {"reproduced": "better", "not_reproduced": "worse", "not_comparable": "same"}
Z95 = 1.959963984540054


class Missing(LookupError):
    """A quantity a claim names that ``results.json`` does not carry."""


def paper_comparison(results: Mapping) -> PaperComparison | None:
    """The run's ``report.paper`` block, validated again (``None`` if the run has none)."""
    data = (((results.get("scenario") or {}).get("settings") or {}).get("report") or {}).get("paper")
    if data is None:
        return None
    try:
        return PaperComparison.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        key = ".".join(["scenario.settings.report.paper", *map(str, first["loc"])])
        raise ValueError(f"results.json: {key}: {first['msg']}") from None


def with_claims(results: Mapping, paper: PaperComparison | None) -> dict:
    """A copy of ``results`` whose recorded scenario carries ``paper`` as its ``report.paper``."""
    out = dict(results)
    scenario = copy.deepcopy(dict(results["scenario"]))
    scenario.setdefault("settings", {}).setdefault("report", {})["paper"] = (
        None if paper is None else paper.model_dump(mode="json"))
    out["scenario"] = scenario
    return out


# --- our side: one quantity of results.json -------------------------------------------------
def _pick(mapping: Mapping, name: str, what: str):
    if name in mapping:
        return mapping[name]
    close = difflib.get_close_matches(name, [str(k) for k in mapping], n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise Missing(f"{what} has no {name!r}{hint}")


def _at(series: Mapping, k: int) -> dict:
    if k > len(series["mean"]) or series["mean"][k - 1] is None:
        raise Missing(f"no value at k = {k}")
    return {"mean": series["mean"][k - 1], "low": series["low"][k - 1], "high": series["high"][k - 1]}


def _wilson(p: float, runs: int) -> tuple[float, float]:
    """The Wilson 95% interval of a success rate over ``runs`` runs."""
    centre = (p + Z95 ** 2 / (2 * runs)) / (1 + Z95 ** 2 / runs)
    half = Z95 * math.sqrt(p * (1 - p) / runs + Z95 ** 2 / (4 * runs ** 2)) / (1 + Z95 ** 2 / runs)
    return centre - half, centre + half


def quantity_value(results: Mapping, q: OurQuantity) -> dict:
    """``{"mean", "low", "high"}`` of ``q`` in ``results`` (raises :class:`Missing`)."""
    if q.metric in CLOSED_LOOP_METRICS:
        budget = _pick(results.get("closed_loop") or {}, str(q.n), "closed_loop (budgets N)")
        summary = budget["summary"]
        m = _pick(summary["methods"], q.method, f"closed_loop at N = {q.n}")
        if q.metric == "closed_loop_cost":
            return {"mean": m["mean_cost"], "low": m["low"], "high": m["high"]}
        if q.metric == "closed_loop_success":
            if m.get("success_rate") is None:
                raise Missing(f"closed_loop at N = {q.n}: {q.method!r} has no success_rate")
            low, high = _wilson(m["success_rate"], summary["runs"])
            return {"mean": m["success_rate"], "low": low, "high": high}
        if q.metric == "closed_loop_vs_baseline":
            if q.method == summary["baseline"]:
                raise Missing(f"{q.method!r} is the baseline itself")
            vs = m.get("vs_baseline")
        else:
            rows = next(h for h in closed_loop_headline(results) if h["n"] == q.n)["rows"]
            row = next(r for r in rows if r["method"] == q.method)
            if row["fixed"]:
                raise Missing(f"{q.method!r} is the fixed list itself")
            vs = row["vs_fixed"]
        if not vs:
            raise Missing(f"closed_loop at N = {q.n}: {q.method!r} has no {q.metric}")
        return {"mean": vs["percent"], "low": vs["low"], "high": vs["high"]}
    if q.metric in PAIRED_METRICS:
        paired = paired_versus_fixed(results)
        if not paired:
            raise Missing("the results carry no versus_fixed_list")
        diff = _pick(paired, q.method, "versus_fixed_list")
        return _at(_pick(diff, q.metric.removesuffix("_vs_fixed"), f"versus_fixed_list of {q.method!r}"), q.k)
    m = _pick(results["methods"], q.method, "methods")
    return _at(_pick(m["slots"], q.metric, f"methods.{q.method}.slots"), q.k)


def quantity_label(results: Mapping, q: OurQuantity) -> str:
    """E.g. ``static greedy: failures at k = 3`` or ``oracle: success at N = 30``."""
    w, info = cost_wording(results), closed_loop_info(results)
    where = f"at N = {q.n}" if q.n is not None else f"at k = {q.k}"
    words = {"failures": "failures", "best_cost": f"mean {w['cost_label']}", "value": "objective f",
             "regret": "regret", "cost_with_fallback": "cost with fallback",
             "failures_vs_fixed": "failures − fixed list's (paired)",
             "best_cost_vs_fixed": f"{w['cost_label']} − fixed list's (paired)",
             "value_vs_fixed": "objective f − fixed list's (paired)",
             "closed_loop_cost": f"mean {info['metric']} per run", "closed_loop_success": "success (runs reaching the goal)",
             "closed_loop_vs_baseline": f"{info['metric']} vs {display_name(results, info['baseline'] or 'baseline')}",
             "closed_loop_vs_fixed": f"{info['metric']} vs the fixed list"}
    return f"{display_name(results, q.method)}: {words[q.metric]} {where}"


def quantity_text(results: Mapping, q: OurQuantity, v: Mapping) -> str:
    """A value with its interval, in the metric's own format."""
    unit, suffix = cost_wording(results)["cost_unit"], ""
    if q.metric == "failures":
        test = results.get("sizes", {}).get("test")
        fmt, suffix = "{:.0f}".format, f" / {test}" if test else ""
    elif q.metric == "closed_loop_success":
        fmt = lambda x: f"{100 * x:.1f}%"  # noqa: E731
    elif q.metric in ("closed_loop_vs_baseline", "closed_loop_vs_fixed"):
        fmt = lambda x: f"{x:+.1f}%"  # noqa: E731
    elif q.metric == "failures_vs_fixed":
        fmt = "{:+.0f}".format
    elif q.metric in ("value", "regret", "value_vs_fixed"):
        fmt = "{:.3f}".format
    elif q.metric == "best_cost_vs_fixed":
        fmt, suffix = lambda x: ("+" if x >= 0 else "") + number(x), f" {unit}" if unit else ""  # noqa: E731
    else:
        fmt, suffix = number, f" {unit}" if unit and q.metric != "closed_loop_cost" else ""
    low, high = v.get("low"), v.get("high")
    interval = "" if low is None or high is None else f" [{fmt(low)}, {fmt(high)}]"
    return f"{fmt(v['mean'])}{suffix}{interval}"


# --- the verdict ----------------------------------------------------------------------------
def _interval(v: Mapping | float) -> tuple[float, float]:
    if isinstance(v, (int, float)):
        return float(v), float(v)
    low, high = v.get("low"), v.get("high")
    return (v["mean"], v["mean"]) if low is None or high is None else (low, high)


def check_outcome(value: Mapping, other: Mapping | float, below: bool) -> str:
    """``holds`` (the interval lies wholly on the claimed side), ``contradicted`` (wholly on
    the other side) or ``undecided``."""
    (a_low, a_high), (b_low, b_high) = _interval(value), _interval(other)
    if (a_high < b_low) if below else (a_low > b_high):
        return "holds"
    if (a_low > b_high) if below else (a_high < b_low):
        return "contradicted"
    return "undecided"


OUTCOME_WORDS = {"holds": "holds with 95% confidence", "contradicted": "is contradicted with 95% confidence",
                 "undecided": "is within noise (the intervals overlap)"}
CHECKS_WORDS = {"holds": "every check holds with 95% confidence",
                "contradicted": "a check is contradicted with 95% confidence",
                "undecided": "a check is within noise"}


def _check(results: Mapping, c) -> tuple[str, str]:
    """The outcome of one check and its sentence (raises :class:`Missing`)."""
    below = c.below is not None
    side = c.below if below else c.above
    value = quantity_value(results, c.quantity)
    if isinstance(side, (int, float)):
        other, other_text = side, f"{side:g}"
    else:
        measured = quantity_value(results, side)
        other = {k: (None if v is None else c.factor * v) for k, v in measured.items()}
        scale = "" if c.factor == 1 else f"{c.factor:g} × "
        other_text = f"{scale}{quantity_label(results, side)} ({quantity_text(results, side, measured)})"
    outcome = check_outcome(value, other, below)
    return outcome, (f"Check: {quantity_label(results, c.quantity)}, {quantity_text(results, c.quantity, value)}, "
                     f"{'below' if below else 'above'} {other_text}: {OUTCOME_WORDS[outcome]}.")


def paper_rows(results: Mapping, paper: PaperComparison | None = None) -> list[dict]:
    """One row per claim: ``claim``, ``paper``, ``ours`` (label, text or missing), ``verdict``,
    ``sentence``, ``checks`` (one sentence each), ``outcome`` of the checks together
    (``holds`` if every one holds, ``contradicted`` if one is, else ``undecided``; ``None``
    without checks) and ``warnings`` (each naming the claim's key)."""
    paper = paper if paper is not None else paper_comparison(results)
    if paper is None:
        return []
    rows = []
    for i, claim in enumerate(paper.claims):
        key = f"report.paper.claims.{i}"
        warnings, ours = [], []
        for j, q in enumerate(claim.ours):
            try:
                ours.append({"label": quantity_label(results, q), "text": quantity_text(results, q, quantity_value(results, q))})
            except Missing as exc:
                ours.append({"label": quantity_label(results, q), "text": None})
                warnings.append(f"{key}.ours.{j}: not in results.json: {exc}")
        outcomes, checks = [], []
        for j, c in enumerate(claim.checks):
            try:
                outcome, text = _check(results, c)
            except Missing as exc:
                warnings.append(f"{key}.checks.{j}: not in results.json: {exc}")
                checks.append("Check: cannot be made (a quantity is not in results.json).")
                continue
            outcomes.append(outcome)
            checks.append(text)
        outcome = (None if not outcomes or len(outcomes) < len(claim.checks) else "holds" if
                   all(o == "holds" for o in outcomes) else "contradicted" if "contradicted" in outcomes
                   else "undecided")
        verdict = claim.verdict or ("reproduced" if outcome == "holds" else "not_reproduced" if outcome else None)
        if claim.verdict == "reproduced" and outcome in ("undecided", "contradicted"):
            warnings.append(f"{key}.verdict: written 'reproduced', but {CHECKS_WORDS[outcome]}")
        if claim.verdict == "not_reproduced" and outcome == "holds":
            warnings.append(f"{key}.verdict: written 'not_reproduced', but {CHECKS_WORDS['holds']}")
        if verdict is None:
            sentence = "Cannot be decided: a checked quantity is not in results.json."
        else:
            why = claim.reason.strip() or CHECKS_WORDS[outcome]
            sentence = f"{VERDICT_WORDS[verdict]}: {why}" + ("" if why.endswith(".") else ".")
        rows.append({"claim": claim.claim, "paper": claim.paper, "ours": ours, "verdict": verdict,
                     "sentence": sentence, "checks": checks, "outcome": outcome, "warnings": warnings})
    return rows


def paper_section(results: Mapping) -> str:
    """The section (empty if the run names no paper)."""
    paper = paper_comparison(results)
    if paper is None:
        return ""
    rows = []
    for r in paper_rows(results, paper):
        ours = "<br>".join(f"{esc(o['label'])}: " + (f"<b>{esc(o['text'])}</b>" if o["text"] is not None
                                                     else "<span class=warn>not in results.json</span>")
                           for o in r["ours"])
        cls = VERDICT_CLASS.get(r["verdict"], "warn")
        verdict = f"<span class={cls}>{esc(r['sentence'])}</span>"
        check = "".join(f"<br><span class=ci>{esc(c)}</span>" for c in r["checks"])
        warn = "".join(f"<br><span class=warn>⚠ {esc(w)}</span>" for w in r["warnings"])
        rows.append(f"<tr><td>{esc(r['claim'])}</td><td>{esc(r['paper'])}</td><td>{ours}</td>"
                    f"<td>{verdict}{check}{warn}</td></tr>")
    return (f"<h2>The paper beside us</h2><p class=note>{esc(paper.source)}. The paper's figures as "
            "published; ours read from this run's results.json (95% CIs; a check holds with "
            "confidence when its interval lies wholly on the claimed side). Verdicts and reasons "
            "are written in the scenario's <code>report.paper</code>; a verdict the numbers do "
            "not support is flagged ⚠.</p><div class=scroll><table class=paper><tr><th>claim "
            "(paper)</th><th>paper</th><th>this run</th><th>verdict</th></tr>"
            + "".join(rows) + "</table></div>")
