"""A meshcat replay of one closed-loop rover run for the report (main process).

The terrain as a coloured mesh, the goal, the rover moving pose by pose, and at every step
the trajectories it costed (blue) and the one it followed (green), written as one HTML file
that opens from disk (:class:`toolbox.report.meshcat.Canvas`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext
from toolbox.navigation.domain import RoverState
from toolbox.report.meshcat import BLUE, GREEN, RED, Canvas, polyline_segments

GOAL_COLOUR = (1.0, 0.85, 0.0, 0.9)
ROVER_COLOUR = (0.15, 0.15, 0.15, 1.0)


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


def record_rover_run(run: RoverRun, path: str | Path) -> Path:
    """Write one rover run as a self-contained meshcat HTML file; return its path."""
    canvas = Canvas()
    centre = run.poses[0, :2]
    canvas.camera([centre[0] - 25.0, centre[1] - 25.0, 35.0], [centre[0], centre[1], 0.0])
    canvas.coloured_mesh("terrain", run.ground_vertices, run.ground_faces, run.ground_colours)
    canvas.polyline("executed_path", np.column_stack([run.path, np.full(len(run.path), 0.15)]), 4.0, RED)
    canvas.cylinder("goal", 1.0, 0.3, GOAL_COLOUR)
    canvas.place("goal", [float(run.goal[0]), float(run.goal[1]), 0.15])
    canvas.box("rover", (1.2, 0.8, 0.5), ROVER_COLOUR)
    for t, (paths, best) in enumerate(zip(run.candidates, run.chosen)):
        start, end = polyline_segments(paths, 0.1)
        canvas.segments(f"candidates/step_{t:03d}/all", start, end, 1.5, BLUE)
        s2, e2 = polyline_segments(np.asarray(paths, dtype=float)[best:best + 1], 0.12)
        canvas.segments(f"candidates/step_{t:03d}/followed", s2, e2, 4.0, GREEN)
        canvas.visible(f"candidates/step_{t:03d}", False)
    canvas.start_recording(frames_per_second=1.0 / run.seconds_per_step)
    for k in range(1, len(run.candidates)):  # an animated property holds its first keyframe before it
        canvas.visible(f"candidates/step_{k:03d}", False, 0.0)
    for t, pose in enumerate(run.poses):
        when = t * run.seconds_per_step
        canvas.place("rover", [float(pose[0]), float(pose[1]), 0.25], yaw_rad=float(pose[2]), time_s=when)
        if t < len(run.candidates):
            canvas.visible(f"candidates/step_{t:03d}", True, when)
        if 0 < t <= len(run.candidates):
            canvas.visible(f"candidates/step_{t - 1:03d}", False, when)
    canvas.finish_recording()
    return canvas.write_html(path)


def ground_mesh(terrain, max_vertices: int = 128) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The overhead image as a coloured triangle mesh (vertices at cell centres):
    vertices ``(3, V)``, faces ``(3, M)``, colours ``(3, V)``."""
    step = max(1, int(np.ceil(max(terrain.shape) / max_vertices)))
    rows = np.arange(0, terrain.shape[0], step)
    cols = np.arange(0, terrain.shape[1], step)
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    xy = np.asarray(terrain.centre_of(rr.ravel(), cc.ravel()), dtype=float).reshape(-1, 2)
    vertices = np.column_stack([xy, np.zeros(len(xy))]).T
    colours = terrain.overhead_rgb[rr, cc].reshape(-1, 3).T / 255.0
    h, w = rr.shape
    idx = np.arange(h * w).reshape(h, w)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, d]), np.stack([a, d, c])], axis=1)
    return vertices, faces, colours


class _Recorder:
    """Wraps a policy and keeps what it returned at every step."""

    def __init__(self, policy, n_slots: int):
        self.policy, self.n_slots, self.orders = policy, n_slots, []

    def __call__(self, features, n_slots):
        order = np.asarray(self.policy(features, n_slots)).ravel()
        self.orders.append(order[: self.n_slots])
        return order


def rover_recording(domain, context: ReportContext, n_slots: int) -> list[dict]:
    """A meshcat replay of test run 0 with the main method: terrain, rover, candidates per step."""
    name = context.main_method
    if name is None or name not in context.policies:
        return []
    recorder = _Recorder(context.policies[name], n_slots)
    runs = domain.closed_loop("test", [0], {name: recorder}, n_slots, record_paths=True, builtins=())
    run = runs["runs"][0]
    result = run["results"][name]
    poses = np.column_stack([np.asarray(result["path_m"]), np.asarray(result["heading_rad"])])
    candidates, chosen = [], []
    for t, order in enumerate(recorder.orders[: len(poses) - 1]):
        state = RoverState(split="test", map_index=run["map_index"], pose=tuple(poses[t]),
                           goal_m=tuple(run["goal_m"]))
        paths = domain.candidate_paths_m(state, order)
        # the path followed is the one whose samples pass closest to the next pose
        gaps = np.linalg.norm(paths - poses[t + 1, :2], axis=2).min(axis=1)
        candidates.append(paths)
        chosen.append(int(gaps.argmin()))
    terrain = domain.terrain("test", run["map_index"])
    vertices, faces, colours = ground_mesh(terrain)
    folder = Path(context.out_dir) / "recordings"
    folder.mkdir(exist_ok=True)
    record_rover_run(RoverRun(vertices, faces, colours, poses, candidates, chosen,
                              np.asarray(result["path_m"]), np.asarray(run["goal_m"])),
                     folder / "rover_test_000.html")
    return [{"kind": "recording", "section": "Meshcat recordings", "path": "recordings/rover_test_000.html",
             "title": f"test run 0 with {name} at N = {n_slots}",
             "caption": (f"{result['steps']} steps, {result['status']}, traversal cost "
                         f"{result['traversal_cost']:.1f}: the terrain, the rover, the {n_slots} "
                         "trajectories costed at each step (blue) and the one followed (green)")}]
