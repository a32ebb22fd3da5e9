"""The words a report uses for a run, from what the domain declared in its results.

* ``results["closed_loop_info"]`` (:class:`toolbox.domain.ClosedLoopDomain`): ``baseline``,
  ``metric`` (what a run costs), ``budget_label`` (what N counts), ``display_names`` of the
  built-in policies, and optionally ``runs``, ``colours`` and ``dotted``;
* ``results["report_wording"]`` (any domain): ``cost_label`` (what an action's cost is, e.g.
  ``execution time``) and ``cost_unit`` (e.g. ``s``); ``closed_loop_info`` may carry the same
  two keys. Without them the offline curves speak of the neutral "best cost".
"""

from __future__ import annotations

from collections.abc import Mapping

NEUTRAL_INFO = {"metric": "cost", "budget_label": "actions per step", "runs": "held-out starts and goals",
                "display_names": {}, "colours": {}, "dotted": []}
NEUTRAL_COST = {"cost_label": "best cost", "cost_unit": ""}


def closed_loop_info(results: Mapping) -> dict:
    """``results["closed_loop_info"]`` over the neutral defaults; the baseline defaults to
    the one the summaries were computed against."""
    info = {**NEUTRAL_INFO, **(results.get("closed_loop_info") or {})}
    if "baseline" not in info:
        summaries = [b["summary"] for b in (results.get("closed_loop") or {}).values()]
        info["baseline"] = summaries[0].get("baseline") if summaries else None
    return info


def cost_wording(results: Mapping) -> dict[str, str]:
    """``cost_label``, ``cost_unit`` and the axis title of an action's cost (``axis``: e.g.
    ``mean execution time (s)``, or ``mean best cost`` when the domain declares nothing)."""
    declared = {k: v for source in (results.get("closed_loop_info") or {}, results.get("report_wording") or {})
                for k, v in source.items() if k in NEUTRAL_COST and isinstance(v, str) and v}
    wording = {**NEUTRAL_COST, **declared}
    unit = f" ({wording['cost_unit']})" if wording["cost_unit"] else ""
    return {**wording, "axis": f"mean {wording['cost_label']}{unit}"}


def display_name(results: Mapping, name: str) -> str:
    """A method's name on the page: built-in policies by the names their domain gives them."""
    return closed_loop_info(results)["display_names"].get(name, name)
