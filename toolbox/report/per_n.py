"""The headline at every N: per list length, did a learned list beat the best fixed list, and
how much of the room the context leaves did it take.

At each shown k (every k up to 5; beyond, 1, 2, 3, 5, 10 and the largest): every learned
method's failures and mean best cost after its first k actions, the paired differences
against the fixed list (95% CI, with the verdict), and the *room captured*,
``(fixed − learned) / (fixed − oracle)`` in mean best cost, where the oracle is the cheapest
library action per environment. Results written by ``toolbox.run`` carry the captured share
with a paired bootstrap CI (``results["room_captured"]``); for older results it is the point
value from the means (``estimated``), since the per-environment costs are not in the file.

Where the oracle leaves room (at least :data:`MIN_ROOM_PERCENT`) and the best learned list
takes less than half of it, :func:`room_reason` says why, measured: the share the same list
takes on its own training environments (``results["room_captured_train"]``, in-sample). A
list that takes most of the room there but little on test environments fits its training
environments and does not carry over; one that takes little even there gets no help from
its inputs.
"""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.report.plots import role
from toolbox.report.summary import fixed_list, number, paired_versus_fixed, verdict
from toolbox.report.wording import cost_wording

MIN_ROOM_PERCENT = 10.0
"""An oracle at least this much cheaper than the fixed list leaves room worth capturing."""


def shown_slots(n: int) -> list[int]:
    """The list lengths a headline shows (1-based)."""
    return list(range(1, n + 1)) if n <= 5 else sorted({k for k in (1, 2, 3, 5, 10, n) if k <= n})


def _at(entry: Mapping | None, k: int) -> dict | None:
    """``{"mean", "low", "high"}`` at slot ``k`` (1-based) of a per-slot entry."""
    if not entry or entry.get("mean") is None or entry["mean"][k - 1] is None:
        return None
    return {key: entry[key][k - 1] for key in ("mean", "low", "high") if entry.get(key) is not None}


def _oracle_cost(results: Mapping) -> list[float] | None:
    room = results.get("context_headroom") or {}
    return ((room.get("per-environment oracle") or {}).get("best_cost") or {}).get("mean")


def _room(results: Mapping, name: str, fixed: str, k: int) -> dict | None:
    """The captured share at k: with its CI when the results carry it, else from the means."""
    stored = (results.get("room_captured") or {}).get("methods", {}).get(name)
    if stored is not None:
        at = _at(stored, k)
        return None if at is None else {**at, "estimated": False}
    oracle = _oracle_cost(results)
    cost = _at(results["methods"][name]["slots"].get("best_cost"), k)
    base = _at(results["methods"][fixed]["slots"].get("best_cost"), k)
    if not oracle or cost is None or base is None or base["mean"] - oracle[k - 1] <= 1e-9 * max(abs(base["mean"]), 1):
        return None
    return {"mean": (base["mean"] - cost["mean"]) / (base["mean"] - oracle[k - 1]), "estimated": True}


def _gain_percent(results: Mapping, fixed: str, k: int) -> float | None:
    stored = (results.get("room_captured") or {}).get("oracle_gain_percent")
    if stored:
        return stored[k - 1]
    oracle = _oracle_cost(results)
    base = _at(results["methods"][fixed]["slots"].get("best_cost"), k)
    if not oracle or base is None or not base["mean"]:
        return None
    return 100 * (base["mean"] - oracle[k - 1]) / base["mean"]


def _first_cost(results: Mapping, name: str, k: int) -> float | None:
    """Mean cost of what stopping at the first success returns after at most k actions (the
    slot metrics measure best of k); None for results that predate it."""
    values = ((results.get("anytime") or {}).get(name) or {}).get("first_success_cost")
    return values[k - 1] if values and len(values) >= k else None


def per_n_headline(results: Mapping) -> list[dict]:
    """One entry per shown k: the fixed list's numbers, every learned method's, and the best."""
    fixed = fixed_list(results)
    if fixed is None:
        return []
    paired = paired_versus_fixed(results)
    methods = results["methods"]
    learned = [n for n, m in methods.items() if role(m) == "learned"]
    out = []
    for k in shown_slots(results["sizes"]["slots"]):
        rows = []
        for name in learned:
            slots = methods[name]["slots"]
            row = {"method": name, "failures": _at(slots.get("failures"), k),
                   "best_cost": _at(slots.get("best_cost"), k), "room": _room(results, name, fixed, k),
                   "room_train": _at((results.get("room_captured_train") or {}).get("methods", {}).get(name), k),
                   "first_cost": _first_cost(results, name, k)}
            for key in ("failures", "best_cost"):
                d = _at((paired.get(name) or {}).get(key), k)
                row[f"{key}_vs_fixed"] = d and {**d, "verdict": verdict(d["low"], d["high"])}
            rows.append(row)
        scored = [r for r in rows if r["best_cost"]]
        best = min(scored, key=lambda r: ((r["failures"] or {}).get("mean", 0), r["best_cost"]["mean"]),
                   default=None)
        out.append({"k": k, "fixed": fixed, "fixed_first_cost": _first_cost(results, fixed, k),
                    "fixed_failures": _at(methods[fixed]["slots"].get("failures"), k),
                    "fixed_best_cost": _at(methods[fixed]["slots"].get("best_cost"), k),
                    "oracle_gain_percent": _gain_percent(results, fixed, k),
                    "rows": rows, "best": best and best["method"],
                    "beats": {key: sum(bool(r[f"{key}_vs_fixed"]) and r[f"{key}_vs_fixed"]["verdict"] == "better"
                                       for r in rows) for key in ("failures", "best_cost")}})
    return out


def room_text(room: Mapping | None) -> str:
    """``64% [40, 85]`` (or ``≈64%`` from the means; ``–`` without room)."""
    if not room:
        return "–"
    if room.get("estimated") or room.get("low") is None:
        return f"≈{100 * room['mean']:.0f}%"
    return f"{100 * room['mean']:.0f}% [{100 * room['low']:.0f}, {100 * room['high']:.0f}]"


def room_reason(entry: Mapping, row: Mapping) -> str | None:
    """Why ``row``'s list takes less than half the room at ``entry``'s k, measured; None where
    it takes more, where there is little room, or where the results do not say."""
    gain, room, train = entry["oracle_gain_percent"], row["room"], row.get("room_train")
    if gain is None or gain < MIN_ROOM_PERCENT or not room or not train:
        return None
    if room["mean"] >= 0.5 and (room.get("low") is None or room["low"] > 0):
        return None
    share = f"{100 * train['mean']:.0f}%"
    if train["mean"] >= 0.5:
        return f"on its training environments it takes {share}: it does not carry over to new ones"
    return f"even on its training environments it takes only {share}: its inputs do not tell them apart"


def per_n_sentences(results: Mapping) -> list[str]:
    """One line per shown k: does the best learned list beat the fixed list, and its room."""
    w = cost_wording(results)
    unit = f" {w['cost_unit']}" if w["cost_unit"] else ""
    envs = results["sizes"]["test"]
    lines = []
    for entry in per_n_headline(results):
        best = next((r for r in entry["rows"] if r["method"] == entry["best"]), None)
        if best is None:
            continue
        parts = []
        for key, label in (("failures", "failures"), ("best_cost", w["cost_label"])):
            d = best[f"{key}_vs_fixed"]
            if d:
                fmt = (lambda v: f"{v:+.0f}") if key == "failures" else (lambda v: f"{'+' if v >= 0 else ''}{number(v)}")
                parts.append(f"{label} {fmt(d['mean'])}{'' if key == 'failures' else unit} "
                             f"[{fmt(d['low'])}, {fmt(d['high'])}] ({d['verdict']})")
        fails = "" if not best["failures"] else f"{best['failures']['mean']:.0f} of {envs} failed, "
        gain = entry["oracle_gain_percent"]
        room = ("" if gain is None else
                f"; the oracle is {gain:.1f}% cheaper than the fixed list"
                + (f", {room_text(best['room'])} of that room captured" if best["room"] else "")
                + (f" ({why})" if (why := room_reason(entry, best)) else ""))
        n_learned = sum(1 for r in entry["rows"] if r["best_cost"])
        tally = "; ".join(f"{entry['beats'][key]} of {n_learned} learned lists beat the fixed list on {label}"
                          for key, label in (("failures", "failures"), ("best_cost", w["cost_label"]))
                          if any(r[f"{key}_vs_fixed"] for r in entry["rows"]))
        lines.append(f"N = {entry['k']}: {best['method']} ({fails}mean {w['cost_label']} "
                     f"{number(best['best_cost']['mean'])}{unit})"
                     + (" against the fixed list: " + ", ".join(parts) if parts else "")
                     + room + "." + (f" {tally}." if tally else ""))
    return lines
