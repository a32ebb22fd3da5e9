"""A meshcat recording of one planning query: the listed seeds, the ones tried and the
trajectory executed (the arm stays at its start when none succeeded), with the hand's start
and goal marked."""

from __future__ import annotations

from pathlib import Path

from toolbox.manipulation.scene.procedural import Scene


def record_query(domain, scene: Scene, result, path: str | Path) -> Path:
    """A meshcat recording of one query: the listed seeds, the executed trajectory, the
    hand's start and goal."""
    from toolbox.manipulation.report.recording import Episode, record_episode

    seeds = domain.seeds(scene)
    outcome = {a: a == result.action for a in result.tried}
    executed = result.trajectory if result.success else None
    # none succeeded: the arm stays at its start
    trajectory = seeds.straight.waypoints[:1] if executed is None else executed
    lines = [f"Listed: {', '.join(result.actions)}.",
             f"Tried in order: {', '.join(result.tried)}; " +
             (f"{result.action} succeeded." if result.success else "none succeeded.")]
    episode = Episode(
        scene_sdf=scene.to_sdf(), boxes=scene.boxes,
        library_paths=[domain.tool_path(s.waypoints) for s in seeds.library],
        straight_path=domain.tool_path(seeds.straight.waypoints),
        chosen_paths=[domain.tool_path(seeds.by_id(a).waypoints) for a in result.actions],
        chosen_labels=[f"{a} ({'succeeds' if outcome.get(a) else 'collides' if a in outcome else 'not tried'})"
                       for a in result.actions],
        trajectory=trajectory, max_speed_rad_s=domain.config.max_speed_rad_s,
        executed_path=None if executed is None else domain.tool_path(executed),
        executed_succeeds=bool(result.success), title=f"Query ({scene.family})",
        caption=lines, robot=domain.config.robot)
    return record_episode(episode, path)


