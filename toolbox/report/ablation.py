"""Several runs of one problem set as one ablation: what each change of settings bought.

Each study names its parent (the run it changes); the settings that differ between the two
are read from their ``results.json`` (a field one run did not have yet counts as its default,
a file by its name, not its folder), and beside them the numbers at k = 1 and at k = 3 (or N):
the best learned list's failures and mean cost, the best fixed list's, the library oracle's
(the best seed per problem), and the change of the best learned list's failures from the
parent's. The runs are separate: differences between them are not paired, so each number
keeps its own 95% CI.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import PurePath

from toolbox.report.markdown import _cell, _table
from toolbox.report.plots import role
from toolbox.report.summary import fixed_list, number
from toolbox.report.wording import cost_wording

IGNORED = ("name", "description", "report", "methods")
"""Top-level settings that do not change what a run measures."""


def flat(settings, prefix: str = "") -> dict[str, object]:
    """``{"domain.optimizer.max_iterations": 40, ...}`` of nested settings."""
    if isinstance(settings, Mapping):
        out: dict[str, object] = {}
        for key, value in settings.items():
            out.update(flat(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: settings}


def _shown(value) -> str:
    if isinstance(value, str) and ("/" in value or "\\" in value):
        return PurePath(value).name  # a file by its name: clones and machines differ
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


def changes(parent: Mapping, child: Mapping, defaults: Mapping[str, object]) -> list[str]:
    """``key: old → new`` for every setting that differs (a missing key is its default)."""
    a = flat({k: v for k, v in parent.items() if k not in IGNORED})
    b = flat({k: v for k, v in child.items() if k not in IGNORED})
    out = []
    for key in sorted(set(a) | set(b)):
        old, new = a.get(key, defaults.get(key)), b.get(key, defaults.get(key))
        if old is None and key not in a:
            old = defaults.get(key)
        if _shown(old) != _shown(new):
            out.append(f"{key}: {_shown(old)} → {_shown(new)}")
    return out


def _at(results: Mapping, name: str, metric: str, k: int) -> dict | None:
    entry = (results["methods"][name]["slots"].get(metric) or {})
    if not entry or entry["mean"][k - 1] is None:
        return None
    return {key: entry[key][k - 1] for key in ("mean", "low", "high")}


def _best_learned(results: Mapping, k: int) -> str | None:
    learned = [n for n, m in results["methods"].items() if role(m) == "learned" and _at(results, n, "best_cost", k)]
    return min(learned, key=lambda n: ((_at(results, n, "failures", k) or {}).get("mean", 0),
                                       _at(results, n, "best_cost", k)["mean"]), default=None)


def _library_oracle(results: Mapping) -> str | None:
    """The oracle over the library alone (the best seed per problem), else any oracle."""
    oracles = [n for n, m in results["methods"].items() if role(m) == "oracle"]
    return next((n for n in oracles if "everything" not in n), oracles[0] if oracles else None)


def _fails(results: Mapping, name: str | None, k: int) -> str:
    d = name and _at(results, name, "failures", k)
    return "–" if not d else f"{d['mean']:.0f} [{d['low']:.0f}, {d['high']:.0f}]"


def ablation_page(title: str, studies: Sequence[tuple[str, str | None, Mapping]],
                  defaults: Mapping[str, object]) -> str:
    """The Markdown page of ``studies``: ``(name, parent name or None, results)`` in order."""
    by_name = {name: results for name, _, results in studies}
    first = studies[0][2]
    w = cost_wording(first)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""
    k_last = min(3, first["sizes"]["slots"])
    rows = []
    for name, parent, results in studies:
        settings = results["scenario"].get("settings") or {}
        what = ("the starting point" if parent is None else
                "; ".join(changes(by_name[parent]["scenario"]["settings"], settings, defaults)) or "nothing")
        cells = [f"`{name}`", "–" if parent is None else f"`{parent}`", what]
        for k in sorted({1, k_last}):
            best = _best_learned(results, k)
            cost = best and _at(results, best, "best_cost", k)
            cells += [f"{_fails(results, best, k)} ({best})" if best else "–",
                      "–" if not cost else number(cost["mean"]) + unit,
                      _fails(results, fixed_list(results), k)]
        cells.append(_fails(results, _library_oracle(results), 1))
        if parent is None:
            cells.append("–")
        else:
            here = _at(results, _best_learned(results, k_last) or "", "failures", k_last) if _best_learned(results, k_last) else None
            there_best = _best_learned(by_name[parent], k_last)
            there = there_best and _at(by_name[parent], there_best, "failures", k_last)
            cells.append("–" if not (here and there) else f"{here['mean'] - there['mean']:+.0f}")
        rows.append(cells)
    envs = first["sizes"]["test"]
    head = ["study", "starts from", "settings changed from it"]
    for k in sorted({1, k_last}):
        head += [f"best learned failures at k = {k} [95% CI]", f"its mean {w['cost_label']} at k = {k}",
                 f"fixed list failures at k = {k}"]
    head += ["library oracle failures", f"best learned failures at k = {k_last} vs the parent's"]
    lines = [f"# {title}", "",
             f"One row per run, each on the same {envs} test problems unless its settings say "
             "otherwise; \"starts from\" names the run it changes, and the settings column lists "
             "every setting that differs (a field an older run did not have counts as its "
             "default); a row that changes several settings measures them together, not each "
             "alone. The runs are separate, so the last column is a difference of two "
             "unpaired counts; each count keeps its own 95% CI. The best learned list is the "
             f"learned method with the fewest failures at that k (named after its count).", ""]
    lines += _table(head, rows)
    lines += ["Generated from the runs' `results.json` by `python docs/scripts/results_pages.py`.", ""]
    return "\n".join(_cell(line) if line.startswith("One row") else line for line in lines)
