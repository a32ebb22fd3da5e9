"""What the arm adds to a report: the test scenes as SDFormat files and meshcat recordings of
the test episodes that show what the learned list does (main process, after the evaluation;
see :class:`toolbox.domain.ReportContext`).

The episodes recorded (:func:`episodes_to_record`), for the scenario's main learned method:
a scene where the straight line fails and the learned list succeeds; one where the best
fixed list (static greedy) fails and the learned list succeeds (else the one where the learned
list saves the most execution time over it); and one where the learned list fails (else its
slowest scene). Then the others, in order, up to ``report.recordings``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext
from toolbox.manipulation.seeds.library import STRAIGHT_LINE


def report_assets(domain, context: ReportContext, results: Mapping) -> list[dict]:
    """The scene files, then (if the scenario asks for any) the recordings."""
    assets = scene_files(context)
    if context.n_recordings > 0:
        assets.extend(recordings(domain, context, results))
    return assets


def scene_files(context: ReportContext) -> list[dict]:
    """Every test scene as a Drake-loadable SDFormat file in ``scenes/``."""
    folder = Path(context.out_dir) / "scenes"
    folder.mkdir(exist_ok=True)
    n = context.outcomes["test"]["cost"].shape[0]
    families: dict[str, int] = {}
    for i in range(n):
        scene = context.environment("test", i)
        (folder / f"test_{i:03d}.sdf").write_text(scene.to_sdf(), encoding="utf-8")
        families[scene.family] = families.get(scene.family, 0) + 1
    mix = ", ".join(f"{k} {v}" for k, v in sorted(families.items()))
    html = (f"<p class=note>The {n} test scenes are in <a href='scenes/'>scenes/</a> as SDFormat "
            "files (<code>scenes/test_000.sdf</code> …): the table, target and obstacles with their "
            "poses and sizes; a comment in each names the robot model and the start and goal "
            f"configurations. Families: {mix}. Load one in Drake with "
            "<code>Parser(plant).AddModels('scenes/test_000.sdf')</code>.</p>")
    return [{"kind": "html", "section": "Test scenes", "html": html, "caption": ""}]


def fixed_list_name(context: ReportContext, results: Mapping) -> str | None:
    """The static greedy method of the run, if it has one and its lists are known."""
    return next((n for n, m in (results.get("methods") or {}).items()
                 if m.get("kind") == "static_greedy" and n in context.lists), None)


def episodes_to_record(context: ReportContext, results: Mapping | None = None) -> list[tuple[int, str]]:
    """``(test scene, why it is shown)`` for the ``n_recordings`` episodes to record (see the
    module docstring)."""
    n = context.outcomes["test"]["success"].shape[0]
    if context.main_method is None:
        return [(i, "") for i in range(min(n, context.n_recordings))]
    name = context.main_method
    success, cost = context.outcomes["test"]["success"], context.outcomes["test"]["cost"]
    rows = np.arange(n)[:, None]
    lists = np.asarray(context.lists[name])
    ours_ok = success[rows, lists].any(axis=1)
    ours_cost = np.where(success[rows, lists], cost[rows, lists], np.inf).min(axis=1)
    straight = context.action_ids.index(STRAIGHT_LINE) if STRAIGHT_LINE in context.action_ids else None
    fixed = fixed_list_name(context, results or {})
    cases: list[tuple[np.ndarray, np.ndarray, str]] = []
    if straight is not None:
        cases.append((~success[:, straight] & ours_ok, -np.arange(n), f"the straight line fails and {name} succeeds"))
    if fixed is not None:
        f_lists = np.asarray(context.lists[fixed])
        f_ok = success[rows, f_lists].any(axis=1)
        f_cost = np.where(success[rows, f_lists], cost[rows, f_lists], np.inf).min(axis=1)
        if (~f_ok & ours_ok).any():
            cases.append((~f_ok & ours_ok, -np.arange(n), f"the fixed list ({fixed}) fails and {name} succeeds"))
        else:
            both = f_ok & ours_ok
            saved = np.full(n, -np.inf)
            saved[both] = f_cost[both] - ours_cost[both]
            cases.append((saved > 0, saved, f"{name} saves the most execution time over the fixed list ({fixed})"))
    if (~ours_ok).any():
        cases.append((~ours_ok, -np.arange(n), f"{name} fails"))
    else:
        cases.append((ours_ok, ours_cost, f"{name}'s slowest scene (it fails in none)"))
    chosen: list[tuple[int, str]] = []
    for mask, preference, why in cases:
        free = [i for i in np.flatnonzero(mask) if i not in {c for c, _ in chosen}]
        if free and len(chosen) < context.n_recordings:
            chosen.append((int(max(free, key=lambda i: preference[i])), why))
    chosen += [(i, "") for i in range(n) if i not in {c for c, _ in chosen}]
    return chosen[: context.n_recordings]


def _outcome(success: bool, cost: float) -> str:
    return f"succeeds, {cost:.2f} s" if success else "collides after optimization"


def recordings(domain, context: ReportContext, results: Mapping | None = None) -> list[dict]:
    """One meshcat recording per episode of :func:`episodes_to_record`, in ``recordings/``."""
    folder = Path(context.out_dir) / "recordings"
    folder.mkdir(exist_ok=True)
    for stale in folder.glob("test_*.html"):  # an earlier run's episodes, not this one's
        stale.unlink()
    return [record_test_episode(domain, context, i, why, results)
            for i, why in episodes_to_record(context, results)]


def record_test_episode(domain, context: ReportContext, i: int, why: str,
                        results: Mapping | None = None) -> dict:
    """Record test scene ``i`` as ``recordings/test_{i:03d}.html`` (shown because ``why``)
    from the outcomes and arrays of its evaluations the context holds: of the main method's
    list, the straight line and the fixed list. Returns the report's asset."""
    from toolbox.manipulation.report.recording import Episode, record_episode

    folder = Path(context.out_dir) / "recordings"
    folder.mkdir(exist_ok=True)
    success = context.outcomes["test"]["success"]
    cost = context.outcomes["test"]["cost"]
    ids = context.action_ids
    straight = ids.index(STRAIGHT_LINE) if STRAIGHT_LINE in ids else None
    fixed = fixed_list_name(context, results or {})
    speed = domain.config.max_speed_rad_s
    scene = context.environment("test", i)
    arrays = context.arrays("test", i)
    seeds = domain.seeds(scene)
    chosen = [] if context.main_method is None else [int(j) for j in context.lists[context.main_method][i]]
    ok = [j for j in chosen if success[i, j]]
    best = min(ok, key=lambda j: cost[i, j]) if ok else (chosen[0] if chosen else None)
    trajectory = None if best is None or ids[best] not in arrays else arrays[ids[best]]["trajectory"]
    failed = None
    if straight is not None and not success[i, straight] and STRAIGHT_LINE in arrays:
        failed = domain.tool_path(arrays[STRAIGHT_LINE]["trajectory"])
    tried = "; ".join(f"{k + 1}. {ids[j]} {_outcome(success[i, j], cost[i, j])}" for k, j in enumerate(chosen))
    result = (f"{context.main_method} succeeds: the arm executes {ids[best]}, the fastest success of "
              f"its list, in {cost[i, best]:.2f} s at {speed:g} rad/s." if ok else
              f"{context.main_method} fails: no seed of its list is collision-free after "
              f"optimization (shown: slot 1, {ids[best]}, optimized)." if best is not None else "")
    lines = [f"Shown because {why}." if why else "", f"Seeds {context.main_method} tried, in order: {tried}.",
             result]
    if straight is not None:
        lines.append(f"Straight line (No Seed): {_outcome(success[i, straight], cost[i, straight])}.")
    if fixed is not None:
        f_list = [int(j) for j in context.lists[fixed][i]]
        f_ok = [j for j in f_list if success[i, j]]
        lines.append(f"Fixed list ({fixed}): {', '.join(ids[j] for j in f_list)}: " +
                     (f"succeeds, {min(cost[i, j] for j in f_ok):.2f} s." if f_ok else "fails."))
    title = f"Test scene {i} ({scene.family}): {context.main_method}" if context.main_method else f"Test scene {i}"
    episode = Episode(
        scene_sdf=scene.to_sdf(), boxes=scene.boxes,
        library_paths=[domain.tool_path(seeds.by_id(a).waypoints) for a in ids[: context.n_library]],
        straight_path=domain.tool_path(seeds.straight.waypoints),
        chosen_paths=[domain.tool_path(seeds.by_id(ids[j]).waypoints) for j in chosen],
        chosen_labels=[f"{ids[j]} ({'succeeds' if success[i, j] else 'collides'})" for j in chosen],
        trajectory=trajectory, failed_path=failed, max_speed_rad_s=speed,
        executed_path=None if trajectory is None else domain.tool_path(trajectory),
        executed_succeeds=bool(ok), title=title, caption=[line for line in lines if line],
        robot=domain.config.robot)
    name = f"test_{i:03d}.html"
    record_episode(episode, folder / name)
    return {"kind": "recording", "section": "Meshcat recordings", "path": f"recordings/{name}",
            "title": f"test scene {i} ({scene.family})" + (f": {why}" if why else ""),
            "caption": " ".join(line for line in lines[1:] if line)}
