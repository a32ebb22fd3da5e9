"""Pictures and recordings for a report, per domain (main process, after the evaluation).

A domain may draw its own pictures (``domain.report_assets(context)``, plain files and
data); recordings need Drake's Meshcat and live in :mod:`toolbox.report.recording`, which
the domains do not import (arrows point inward: the report imports domains).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext


def domain_assets(kind: str, domain, context: ReportContext, results) -> list[dict]:
    assets: list[dict] = []
    hook = getattr(domain, "report_assets", None)
    if callable(hook):
        assets.extend(hook(context))
    if kind == "manipulation":
        assets.extend(manipulation_scene_files(context))
        if context.n_recordings > 0:
            assets.extend(manipulation_recordings(domain, context))
    if kind == "navigation":
        from toolbox.report.navigation_pictures import navigation_pictures, rover_recording

        assets.extend(navigation_pictures(domain, context, results.get("closed_loop")))
        if context.n_recordings > 0:
            assets.extend(rover_recording(domain, context, results["sizes"]["slots"]))
    return assets


def manipulation_scene_files(context: ReportContext) -> list[dict]:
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


def _episodes_to_record(context: ReportContext) -> list[int]:
    """Test scenes worth watching: the main method succeeds where the straight line fails first."""
    n = context.outcomes["test"]["success"].shape[0]
    if context.main_method is None:
        return list(range(min(n, context.n_recordings)))
    success = context.outcomes["test"]["success"]
    lists = context.lists[context.main_method]
    ours = success[np.arange(n)[:, None], lists].any(axis=1)
    references = success[:, context.n_library:]
    reference_fails = ~references.any(axis=1) if references.size else np.ones(n, bool)
    order = [i for i in range(n) if ours[i] and reference_fails[i]]
    order += [i for i in range(n) if i not in order]
    return order[: context.n_recordings]


def manipulation_recordings(domain, context: ReportContext) -> list[dict]:
    from toolbox.report.recording import Episode, record_episode

    out_dir = Path(context.out_dir)
    folder = out_dir / "recordings"
    folder.mkdir(exist_ok=True)
    success = context.outcomes["test"]["success"]
    cost = context.outcomes["test"]["cost"]
    ids = context.action_ids
    straight = ids.index("straight_line") if "straight_line" in ids else None
    assets = []
    for i in _episodes_to_record(context):
        scene = context.environment("test", i)
        arrays = context.arrays("test", i)
        seeds = {s.action_id: s for s in domain.seeds(scene)}
        chosen = [] if context.main_method is None else list(context.lists[context.main_method][i])
        ok = [j for j in chosen if success[i, j]]
        best = min(ok, key=lambda j: cost[i, j]) if ok else None
        trajectory = None if best is None else arrays[ids[best]]["trajectory"]
        failed = None
        if straight is not None and not success[i, straight] and "straight_line" in arrays:
            failed = domain.tool_path(arrays["straight_line"]["trajectory"])
        episode = Episode(
            scene_sdf=scene.to_sdf(),
            library_paths=[domain.tool_path(seeds[a].waypoints) for a in ids[: context.n_library]],
            straight_path=domain.tool_path(seeds["straight_line"].waypoints),
            chosen_paths=[domain.tool_path(seeds[ids[j]].waypoints) for j in chosen],
            trajectory=trajectory, failed_path=failed,
            max_speed_rad_s=domain.config.max_speed_rad_s,
        )
        name = f"test_{i:03d}.html"
        record_episode(episode, folder / name)
        straight_text = ("fails" if straight is not None and not success[i, straight] else "succeeds")
        chosen_text = ", ".join(ids[j] for j in chosen)
        assets.append({
            "kind": "recording", "section": "Meshcat recordings", "path": f"recordings/{name}",
            "title": f"test scene {i} ({getattr(scene, 'family', '')})",
            "caption": (f"straight line {straight_text}; {context.main_method} chose {chosen_text}; "
                        + (f"animated: {ids[best]} ({cost[i, best]:.2f} s)" if best is not None
                           else "none of them succeeded")),
        })
    return assets
