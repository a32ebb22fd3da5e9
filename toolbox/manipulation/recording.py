"""Meshcat recordings of test episodes of the arm, and the live view of one scene.

A recording replays stored data only (no optimization): the scene (table, target,
obstacles), the arm, the library's seeds as end-effector traces (thin blue), the
straight-line seed (orange), the seeds a method chose (green) and the optimized trajectory
of the best successful chosen seed animated on the arm, timed as executed at the joint
speed limit. It is written as one HTML file that opens from disk
(:class:`toolbox.report.meshcat.Canvas`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.planning import RobotDiagramBuilder

from toolbox.manipulation.robot import add_arm_and_scene
from toolbox.report.meshcat import BLUE, GREEN, ORANGE, RED, Canvas


@dataclass(frozen=True)
class Episode:
    """Plain data of one recorded test episode."""

    scene_sdf: str
    library_paths: Sequence[np.ndarray]  # (n, 3) tool paths of every library seed
    straight_path: np.ndarray  # (n, 3) tool path of the straight-line seed
    chosen_paths: Sequence[np.ndarray]  # tool paths of the seeds the method chose
    trajectory: np.ndarray | None  # (T, 7) optimized trajectory to animate (None: failed)
    failed_path: np.ndarray | None = None  # tool path of the optimized straight line, if it failed
    max_speed_rad_s: float = 1.0


def _timed(trajectory: np.ndarray, max_speed_rad_s: float, fps: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """Times of the waypoints when every joint moves at most ``max_speed_rad_s``, resampled."""
    steps = np.abs(np.diff(trajectory, axis=0)).max(axis=1) / max_speed_rad_s
    t = np.concatenate([[0.0], np.cumsum(steps)])
    if t[-1] <= 0:
        return np.array([0.0]), trajectory[:1]
    grid = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    q = np.column_stack([np.interp(grid, t, trajectory[:, j]) for j in range(trajectory.shape[1])])
    return grid, q


def record_episode(episode: Episode, path: str | Path) -> Path:
    """Write one episode as a self-contained meshcat HTML file; return its path."""
    return _show(episode, animate=True).write_html(path)


def serve_episode(episode: Episode) -> str:
    """Show one episode live (the arm at its start) and return the Meshcat URL."""
    return _show(episode, animate=False).web_url()


def serve_environment(domain, environment) -> Meshcat:
    """Show one scene live: the library's seeds as tool traces (blue), the straight-line seed
    (orange) and the arm at its start. Returns the live Meshcat (``.web_url()``; keep it
    alive while serving)."""
    seeds = domain.seeds(environment)
    episode = Episode(
        scene_sdf=environment.to_sdf(),
        library_paths=[domain.tool_path(s.waypoints) for s in seeds.library],
        straight_path=domain.tool_path(seeds.straight.waypoints), chosen_paths=[],
        trajectory=seeds.straight.waypoints, max_speed_rad_s=domain.config.max_speed_rad_s)
    return _show(episode, animate=False).meshcat


def _show(episode: Episode, animate: bool) -> Canvas:
    canvas = Canvas()
    canvas.camera([1.9, -1.5, 1.4], [0.55, 0.0, 0.25])
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    arm = add_arm_and_scene(plant, episode.scene_sdf)
    plant.Finalize()
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder.builder(), builder.scene_graph(), canvas.meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="scene"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    for i, p in enumerate(episode.library_paths):
        canvas.polyline(f"library/seed_{i:02d}", p, 1.0, BLUE)
    canvas.polyline("straight_line_seed", episode.straight_path, 3.0, ORANGE)
    for i, p in enumerate(episode.chosen_paths):
        canvas.polyline(f"chosen/slot_{i + 1}", p, 4.0, GREEN)
    if episode.failed_path is not None:
        canvas.polyline("straight_line_optimized_failed", episode.failed_path, 2.0, RED)

    trajectory = episode.trajectory
    if trajectory is None or not animate:  # show the first configuration still
        q0 = np.zeros(plant.num_positions(arm)) if trajectory is None else trajectory[0]
        plant.SetPositions(plant_context, arm, q0)
        visualizer.ForcedPublish(vis_context)
    else:
        times, q = _timed(np.asarray(trajectory, dtype=float), episode.max_speed_rad_s)
        visualizer.StartRecording(set_transforms_while_recording=False)
        for t, qi in zip(times, q):
            context.SetTime(float(t))
            plant.SetPositions(plant_context, arm, qi)
            visualizer.ForcedPublish(vis_context)
        canvas.publish_recording_of(visualizer)
    return canvas
