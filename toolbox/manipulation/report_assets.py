"""What the arm adds to a report: the test scenes as SDFormat files and meshcat recordings of
a few test episodes (main process, after the evaluation; see
:class:`toolbox.domain.ReportContext`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext
from toolbox.manipulation.seeds import STRAIGHT_LINE


def report_assets(domain, context: ReportContext, results: Mapping) -> list[dict]:
    """The scene files, then (if the scenario asks for any) the recordings."""
    assets = scene_files(context)
    if context.n_recordings > 0:
        assets.extend(recordings(domain, context))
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


def episodes_to_record(context: ReportContext) -> list[int]:
    """Test scenes worth watching: first those where the main method succeeds and every
    reference action fails, then the others in order; ``n_recordings`` of them."""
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


def recordings(domain, context: ReportContext) -> list[dict]:
    """One meshcat recording per episode of :func:`episodes_to_record`, in ``recordings/``."""
    from toolbox.manipulation.recording import Episode, record_episode

    folder = Path(context.out_dir) / "recordings"
    folder.mkdir(exist_ok=True)
    success = context.outcomes["test"]["success"]
    cost = context.outcomes["test"]["cost"]
    ids = context.action_ids
    straight = ids.index(STRAIGHT_LINE) if STRAIGHT_LINE in ids else None
    assets = []
    for i in episodes_to_record(context):
        scene = context.environment("test", i)
        arrays = context.arrays("test", i)
        seeds = domain.seeds(scene)
        chosen = [] if context.main_method is None else list(context.lists[context.main_method][i])
        ok = [j for j in chosen if success[i, j]]
        best = min(ok, key=lambda j: cost[i, j]) if ok else None
        trajectory = None if best is None else arrays[ids[best]]["trajectory"]
        failed = None
        if straight is not None and not success[i, straight] and STRAIGHT_LINE in arrays:
            failed = domain.tool_path(arrays[STRAIGHT_LINE]["trajectory"])
        episode = Episode(
            scene_sdf=scene.to_sdf(),
            library_paths=[domain.tool_path(seeds.by_id(a).waypoints) for a in ids[: context.n_library]],
            straight_path=domain.tool_path(seeds.straight.waypoints),
            chosen_paths=[domain.tool_path(seeds.by_id(ids[j]).waypoints) for j in chosen],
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
