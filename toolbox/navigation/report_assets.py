"""What the rover adds to a report: terrain pictures, closed-loop runs drawn on a map, the
trajectories chosen from one state and (if the scenario asks for recordings) meshcat replays
of chosen runs (main process; see :class:`toolbox.domain.ReportContext`).

A replay drives one run with the best learned list, the best fixed list (static greedy) and
Green–Kelly side by side, at the budget N where the learned list gains most on Green–Kelly.
The runs replayed (:func:`runs_to_record`): where the learned list reaches the goal and gains
most on Green–Kelly, where it reaches the goal and gains most on the fixed list, and where it
loses most to Green–Kelly.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext
from toolbox.navigation.pictures import method_colours, navigation_pictures
from toolbox.report.wording import closed_loop_info

BASELINE = "green_kelly"
RECORDING_MESH_VERTICES = 88
"""Vertices along the longer side of a replay's terrain mesh."""


def report_assets(domain, context: ReportContext, results: Mapping) -> list[dict]:
    assets = navigation_pictures(domain, context, results)
    if context.n_recordings > 0:
        assets.extend(rover_recordings(domain, context, results))
    return assets


def compared(context: ReportContext, results: Mapping) -> tuple[str | None, str | None, str | None]:
    """(budget N, best learned method, fixed list) of the replays: the learned method with a
    policy that has the lowest mean cost at the budget where the best learned method's gain on
    the baseline is largest; the static greedy method if it has a policy."""
    closed = results.get("closed_loop") or {}
    methods = results.get("methods") or {}
    learned = [n for n, m in methods.items() if m.get("role") == "learned" and n in context.policies]
    if not learned and context.main_method in context.policies:
        learned = [context.main_method]
    fixed = next((n for n, m in methods.items() if m.get("kind") == "static_greedy" and n in context.policies), None)
    best_at: dict[str, tuple[float, str]] = {}
    for budget, data in closed.items():
        summary = data["summary"]["methods"]
        present = [n for n in learned if n in summary]
        if present:
            name = min(present, key=lambda n: summary[n]["mean_cost"])
            best_at[budget] = ((summary[name].get("vs_baseline") or {}).get("percent", 0.0), name)
    if best_at:
        budget = min(best_at, key=lambda b: (best_at[b][0], int(b)))
        return budget, best_at[budget][1], fixed if fixed in closed[budget]["summary"]["methods"] else None
    return None, (learned[0] if learned else None), fixed


def runs_to_record(closed: Mapping, learned: str, fixed: str | None, n: int) -> list[tuple[int, str]]:
    """``(run index, why)`` of up to ``n`` runs (see the module docstring; the gains are
    among the runs where the learned list reaches the goal)."""
    runs = closed["runs"]
    cost = {m: np.array([r["results"][m]["traversal_cost"] for r in runs]) for m in runs[0]["results"]}
    reached = np.array([r["results"][learned]["success"] for r in runs], dtype=bool)
    cases = []
    if BASELINE in cost:
        cases.append((np.where(reached, cost[BASELINE] - cost[learned], -np.inf),
                      f"{learned} reaches the goal and gains the most on Green–Kelly"))
    if fixed in cost:
        cases.append((np.where(reached, cost[fixed] - cost[learned], -np.inf),
                      f"{learned} reaches the goal and gains the most on the fixed list ({fixed})"))
    if BASELINE in cost:
        cases.append((cost[learned] - cost[BASELINE], f"{learned} loses the most to Green–Kelly"))
    chosen: list[tuple[int, str]] = []
    for gain, why in cases:
        order = [i for i in np.argsort(-gain, kind="stable") if i not in {c for c, _ in chosen}]
        if order and gain[order[0]] > 0 and len(chosen) < n:
            chosen.append((int(order[0]), why))
    return [(runs[i]["index"], why) for i, why in chosen]


def rover_recordings(domain, context: ReportContext, results: Mapping) -> list[dict]:
    """Meshcat replays of the runs of :func:`runs_to_record` (or of test run 0 when the
    results have no closed loop), in ``recordings/``."""
    from toolbox.navigation.recording import RoverRun, _FixedOrder, drive, ground_mesh, record_rover_run

    budget, learned, fixed = compared(context, results)
    if learned is None:
        return []
    closed = results.get("closed_loop") or {}
    n_slots = int(budget) if budget is not None else results["sizes"]["slots"]
    picks = (runs_to_record(closed[budget], learned, fixed, context.n_recordings) if budget is not None
             else [(0, "")])
    if not picks:
        picks = [(closed[budget]["runs"][0]["index"], "")]
    info = closed_loop_info(results)
    colours = method_colours(results, [learned, fixed, BASELINE])
    names = {BASELINE: info["display_names"].get(BASELINE, "Green–Kelly")}
    policies = {learned: context.policies[learned]}
    if fixed is not None:
        policies[fixed] = context.policies[fixed]
    policies[names[BASELINE]] = _FixedOrder(domain.green_kelly_order())
    colours[names[BASELINE]] = colours.pop(BASELINE)
    folder = Path(context.out_dir) / "recordings"
    folder.mkdir(exist_ok=True)
    assets = []
    for index, why in picks:
        run, drives = drive(domain, index, policies, n_slots, colours)
        terrain = domain.terrain("test", run["map_index"])
        vertices, faces, ground = ground_mesh(terrain, RECORDING_MESH_VERTICES)
        caption = [f"Shown because {why}." if why else "",
                   f"Every step each rover costs N = {n_slots} trajectories of the library (thin lines) "
                   "and follows the cheapest (thick) for a short stretch.",
                   f"{learned} picks its N from the terrain around the rover"
                   + (f"; the fixed list ({fixed}) and Green–Kelly cost the same N every step." if fixed
                      else "; Green–Kelly costs the same N every step.")]
        title = f"Test run {index} (map {run['map_index']}), N = {n_slots}"
        record_rover_run(RoverRun(vertices, faces, ground, drives, np.asarray(run["start_pose"]),
                                  np.asarray(run["goal_m"]), title, [c for c in caption if c]),
                         folder / f"rover_test_{index:03d}.html")
        assets.append({
            "kind": "recording", "section": "Meshcat recordings", "path": f"recordings/rover_test_{index:03d}.html",
            "title": f"test run {index} at N = {n_slots}" + (f": {why}" if why else ""),
            "caption": "; ".join(f"{d.label} {d.summary}" for d in drives),
            "legend": [{"label": d.label, "colour": _hex(d.colour)} for d in drives]})
    return assets


def _hex(colour) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in colour[:3])
