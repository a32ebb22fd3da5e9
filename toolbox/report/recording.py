"""Meshcat recordings of manipulation test episodes, made in the main process.

A recording replays stored data only (no optimization): the scene (table, target,
obstacles), the arm, the library's seeds as end-effector traces (thin blue), the
straight-line seed (orange), the seeds ConSeqOpt chose (green) and the optimized trajectory
of the best successful chosen seed animated on the arm, timed as executed at the joint
speed limit. ``Meshcat.StaticHtml()`` turns it into one HTML file that opens from disk.

Meshcat listens on ``localhost`` only; one instance is reused for every recording of a run
(each instance takes a port).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role
from pydrake.planning import RobotDiagramBuilder

from toolbox.files import atomic_write_text
from toolbox.manipulation.robot import ARM_URL, BASE_LINK, make_parser

BLUE = Rgba(0.25, 0.45, 0.95, 0.45)
ORANGE = Rgba(1.0, 0.55, 0.0, 1.0)
GREEN = Rgba(0.1, 0.75, 0.25, 1.0)
RED = Rgba(0.85, 0.1, 0.1, 1.0)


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


_MESHCAT: Meshcat | None = None


def _meshcat() -> Meshcat:
    global _MESHCAT
    if _MESHCAT is None:
        params = MeshcatParams()
        params.host = "localhost"
        _MESHCAT = Meshcat(params)
    return _MESHCAT


def _line(meshcat: Meshcat, path: str, points: np.ndarray, width: float, rgba: Rgba) -> None:
    meshcat.SetLine(path, np.asarray(points, dtype=float).T, width, rgba)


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
    meshcat = _show(episode, animate=True)
    out = Path(path)
    atomic_write_text(out, meshcat.StaticHtml())
    return out


def serve_episode(episode: Episode) -> str:
    """Show one episode live (the arm at its start) and return the Meshcat URL."""
    return _show(episode, animate=False).web_url()


def _show(episode: Episode, animate: bool) -> Meshcat:
    meshcat = _meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    meshcat.SetCameraPose(np.array([1.9, -1.5, 1.4]), np.array([0.55, 0.0, 0.25]))
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    parser = make_parser(plant)
    (arm,) = parser.AddModelsFromUrl(ARM_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_LINK, arm))
    parser.SetAutoRenaming(True)
    parser.AddModelsFromString(episode.scene_sdf, "sdf")
    plant.Finalize()
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder.builder(), builder.scene_graph(), meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="scene"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    for i, p in enumerate(episode.library_paths):
        _line(meshcat, f"library/seed_{i:02d}", p, 1.0, BLUE)
    _line(meshcat, "straight_line_seed", episode.straight_path, 3.0, ORANGE)
    for i, p in enumerate(episode.chosen_paths):
        _line(meshcat, f"chosen/slot_{i + 1}", p, 4.0, GREEN)
    if episode.failed_path is not None:
        _line(meshcat, "straight_line_optimized_failed", episode.failed_path, 2.0, RED)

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
        visualizer.StopRecording()
        visualizer.PublishRecording()
    return meshcat


# --- the rover ------------------------------------------------------------------------------
@dataclass(frozen=True)
class RoverRun:
    """Plain data of one recorded closed-loop run of the rover.

    ``ground_vertices`` ``(3, V)``, ``ground_faces`` ``(3, M)`` and ``ground_colours``
    ``(3, V)`` (RGB in [0, 1]) describe the terrain as a coloured mesh; ``poses`` ``(T, 3)``
    are the rover's (x, y, heading) before each step; ``candidates[t]`` ``(N, S, 2)`` the
    trajectories costed at step t and ``chosen[t]`` the one followed; ``path`` ``(P, 2)`` the
    executed path; ``goal`` the goal point.
    """

    ground_vertices: np.ndarray
    ground_faces: np.ndarray
    ground_colours: np.ndarray
    poses: np.ndarray
    candidates: Sequence[np.ndarray]
    chosen: Sequence[int]
    path: np.ndarray
    goal: np.ndarray
    seconds_per_step: float = 0.25


def _segments(paths: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    start = paths[:, :-1, :].reshape(-1, 2)
    end = paths[:, 1:, :].reshape(-1, 2)
    pad = np.full((len(start), 1), z)
    return np.hstack([start, pad]).T.copy(), np.hstack([end, pad]).T.copy()


def record_rover_run(run: RoverRun, path: str | Path) -> Path:
    """Write one rover run as a self-contained meshcat HTML file; return its path."""
    from pydrake.math import RigidTransform, RotationMatrix

    meshcat = _meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    centre = run.poses[0, :2]
    meshcat.SetCameraPose(np.array([centre[0] - 25.0, centre[1] - 25.0, 35.0]),
                          np.array([centre[0], centre[1], 0.0]))
    meshcat.SetTriangleColorMesh("terrain", np.asfortranarray(run.ground_vertices, dtype=float),
                                 np.asfortranarray(run.ground_faces, dtype=np.int32),
                                 np.asfortranarray(run.ground_colours, dtype=float))
    _line(meshcat, "executed_path", np.column_stack([run.path, np.full(len(run.path), 0.15)]), 4.0, RED)
    from pydrake.geometry import Box, Cylinder

    meshcat.SetObject("goal", Cylinder(1.0, 0.3), Rgba(1.0, 0.85, 0.0, 0.9))
    meshcat.SetTransform("goal", RigidTransform([float(run.goal[0]), float(run.goal[1]), 0.15]))
    meshcat.SetObject("rover", Box(1.2, 0.8, 0.5), Rgba(0.15, 0.15, 0.15, 1.0))
    for t, (paths, best) in enumerate(zip(run.candidates, run.chosen)):
        start, end = _segments(np.asarray(paths, dtype=float), 0.1)
        meshcat.SetLineSegments(f"candidates/step_{t:03d}/all", start, end, 1.5, BLUE)
        s2, e2 = _segments(np.asarray(paths, dtype=float)[best:best + 1], 0.12)
        meshcat.SetLineSegments(f"candidates/step_{t:03d}/followed", s2, e2, 4.0, GREEN)
        meshcat.SetProperty(f"candidates/step_{t:03d}", "visible", False)
    meshcat.StartRecording(frames_per_second=1.0 / run.seconds_per_step,
                           set_visualizations_while_recording=False)
    for k in range(1, len(run.candidates)):  # an animated property holds its first keyframe before it
        meshcat.SetProperty(f"candidates/step_{k:03d}", "visible", False, 0.0)
    for t, pose in enumerate(run.poses):
        when = t * run.seconds_per_step
        X = RigidTransform(RotationMatrix.MakeZRotation(float(pose[2])), [float(pose[0]), float(pose[1]), 0.25])
        meshcat.SetTransform("rover", X, when)
        if t < len(run.candidates):
            meshcat.SetProperty(f"candidates/step_{t:03d}", "visible", True, when)
        if 0 < t <= len(run.candidates):
            meshcat.SetProperty(f"candidates/step_{t - 1:03d}", "visible", False, when)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    out = Path(path)
    atomic_write_text(out, meshcat.StaticHtml())
    return out
