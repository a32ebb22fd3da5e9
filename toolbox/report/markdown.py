"""A finished run as one Markdown page of the manual: what was run, when and by which code,
the headline at every N, every method at a few k, the closed loop and the paper beside it.

Everything on the page is read from the run's ``results.json`` (the same functions as the HTML
report), so a page cannot drift from its run: ``docs/scripts/results_pages.py`` writes the
manual's Results pages with :func:`study_page`, and a test checks that they are current.
"""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.report.paper import paper_rows
from toolbox.report.per_n import per_n_headline, room_reason, room_text, shown_slots
from toolbox.report.plots import role
from toolbox.report.summary import closed_loop_headline, number, signed
from toolbox.report.wording import closed_loop_info, cost_wording

ROLE_WORDS = {"learned": "learned", "baseline": "baseline", "oracle": "oracle (reads the test outcomes)",
              "reference": "reference"}


def _cell(text: str) -> str:
    """Text safe inside a Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return (["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            + ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows] + [""])


def _ci(d: Mapping | None, fmt=number) -> str:
    if not d:
        return "–"
    return f"{fmt(d['mean'])} [{fmt(d['low'])}, {fmt(d['high'])}]"


def _facts(results: Mapping, folder: str, scenario_file: str | None, needs: str | None) -> list[str]:
    sc, sizes, code = results["scenario"], results["sizes"], results.get("code_version") or {}
    when = str(results.get("run_date") or "")[:10] or "an unrecorded date"
    versions = code.get("packages")
    rerun = (f"`python -m toolbox.datasets fetch {needs}`, then " if needs else "") + (
        f"`python -m toolbox.run {scenario_file}`" if scenario_file else "the scenario recorded in `results.json`")
    rows = [["report", f"`reports/{folder}/index.html` (open it from a checkout; it holds the curves, "
                       "pictures and recordings)"],
            ["scenario", f"`{scenario_file}`" if scenario_file else "recorded in `results.json`"],
            ["rerun", rerun],
            ["run", f"{when} by toolbox {code.get('toolbox', '?')} at commit `{code.get('git') or '?'}`"
                    + ("; " + ", ".join(f"{k} {v}" for k, v in versions.items()) if versions else
                       "; package versions not recorded in results.json (`reports/README.md` names them)")],
            ["environments", f"{sizes['train']} training, {sizes['test']} test; a library of "
                             f"{sizes['n_actions']} actions; lists of N = 1..{sizes['slots']}; seed {sc['random_seed']}"]]
    return _table(["", ""], rows)


def _per_n(results: Mapping) -> list[str]:
    entries = per_n_headline(results)
    if not entries:
        return []
    w = cost_wording(results)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""
    first_mode = any(r["first_cost"] is not None for e in entries for r in e["rows"])
    rows = []
    for e in entries:
        best = next((r for r in e["rows"] if r["method"] == e["best"]), None)
        if best is None:
            continue
        cells = [str(e["k"]), best["method"]]
        for key in ("failures", "best_cost"):
            fmt = (lambda v: f"{v:.0f}") if key == "failures" else (lambda v: number(v) + unit)
            diff_fmt = (lambda v: f"{v:+.0f}") if key == "failures" else signed
            mine, theirs, d = best[key], e[f"fixed_{key}"], best[f"{key}_vs_fixed"]
            text = "–" if not mine else fmt(mine["mean"]) + ("" if not theirs else f" vs {fmt(theirs['mean'])}")
            if d:
                text += f": {diff_fmt(d['mean'])} [{diff_fmt(d['low'])}, {diff_fmt(d['high'])}], {d['verdict']}"
            cells.append(text)
        gain = e["oracle_gain_percent"]
        why = room_reason(e, best)
        if first_mode:
            mine, theirs = best["first_cost"], e["fixed_first_cost"]
            cells.append("–" if mine is None else number(mine) + unit
                         + ("" if theirs is None else f" vs {number(theirs)}{unit}"))
        cells += ["–" if gain is None else f"{gain:.1f}%", room_text(best["room"]) + (f" (why: {why})" if why else ""),
                  f"{e['beats']['failures']} / {e['beats']['best_cost']} of "
                  f"{sum(1 for r in e['rows'] if r['best_cost'])}"]
        rows.append(cells)
    estimated = any(r["room"] and r["room"].get("estimated") for e in entries for r in e["rows"])
    head = ["N", "best learned list", "failures vs the fixed list (paired, 95% CI)",
            f"mean {w['cost_label']} vs the fixed list"]
    head += [f"mean {w['cost_label']} stopping at the first success"] if first_mode else []
    head += ["oracle cheaper by", "room captured", "learned lists better (failures / cost)"]
    return (["## At every N", "",
             f"Against the best fixed list, {entries[0]['fixed']}, on the {results['sizes']['test']} test "
             "environments. Room captured: (fixed − learned) / (fixed − oracle) in mean "
             f"{w['cost_label']}, the oracle being the cheapest library action per environment"
             + (" (≈: from the means; these results predate its paired CI)." if estimated else ".")
             + " Failures and costs are best of N (every listed action evaluated, the cheapest "
             "success kept: `plan(mode=\"best\")`)"
             + ("; stopping at the first success (`plan`'s default) gives the same failures and "
                "the cost of its column." if first_mode else "."), ""]
            + _table(head, rows))


def _methods(results: Mapping) -> list[str]:
    w = cost_wording(results)
    unit = f" ({w['cost_unit']})" if w["cost_unit"] else ""
    ks = shown_slots(results["sizes"]["slots"])
    ks = ks if len(ks) <= 3 else [ks[0], ks[len(ks) // 2], ks[-1]]
    rows = []
    for name, m in results["methods"].items():
        slots = m["slots"]
        fails = slots.get("failures") or {}
        cost = slots.get("best_cost") or {}
        rows.append([name, ROLE_WORDS.get(role(m), role(m)),
                     " / ".join("–" if not fails else f"{fails['mean'][k - 1]:.0f}" for k in ks),
                     " / ".join("–" if not cost else number(cost["mean"][k - 1]) for k in ks)])
    k_text = " / ".join(str(k) for k in ks)
    return (["## Every method", "", f"The first k actions of each list, k = {k_text}; "
             f"failures of {results['sizes']['test']}.", ""]
            + _table(["method", "role", f"failures at k = {k_text}", f"mean {w['cost_label']}{unit} at k = {k_text}"],
                     rows))


def _closed_loop(results: Mapping) -> list[str]:
    budgets = closed_loop_headline(results)
    if not budgets:
        return []
    info = closed_loop_info(results)
    lines = ["## Closed loop", "", f"Every method drives the same {budgets[0]['runs']} runs; mean "
             f"{info['metric']} per run (failed runs charged their penalty), paired percentages "
             "with 95% bootstrap CIs over runs.", ""]
    pct = (lambda d: "–" if not d else f"{d['percent']:+.1f}% [{d['low']:+.1f}, {d['high']:+.1f}]")
    for b in budgets:
        rows = [[r["label"], _ci(r), "–" if r["success_rate"] is None else f"{r['success_rate']:.1%}",
                 "baseline" if r["baseline"] else pct(r["vs_baseline"]),
                 "fixed list" if r["fixed"] else pct(r["vs_fixed"])] for r in b["rows"]]
        lines += [f"**N = {b['n']}** ({info['budget_label']})", ""]
        lines += _table(["method", f"mean {info['metric']} [95% CI]", "success", f"vs {b['baseline_label']}",
                         "vs the fixed list"], rows)
    return lines


def _paper(results: Mapping) -> list[str]:
    rows = paper_rows(results)
    if not rows:
        return []
    table = [[r["claim"], r["paper"], "; ".join(f"{o['label']}: {o.get('text') or 'not in results.json'}"
                                                 for o in r["ours"]), r["sentence"]] for r in rows]
    return ["## The paper beside it", ""] + _table(["claim (paper)", "paper", "this run", "verdict"], table)


def study_page(results: Mapping, folder: str, scenario_file: str | None = None,
               needs: str | None = None) -> str:
    """The Markdown page of the run in ``reports/<folder>/`` (``scenario_file`` and the dataset
    it ``needs`` name how to run it again)."""
    sc = results["scenario"]
    lines = [f"# {folder}", "", _cell(sc.get("description") or ""), ""]
    if sc["name"] != folder:  # a study renamed after its run keeps the run's own record
        lines += [f"Run as scenario `{sc['name']}`; the study has since been renamed `{folder}`.", ""]
    lines += _facts(results, folder, scenario_file, needs)
    lines += _per_n(results) + _closed_loop(results) + _methods(results) + _paper(results)
    lines += ["Generated from the run's `results.json` by `python docs/scripts/results_pages.py`.", ""]
    return "\n".join(lines)
