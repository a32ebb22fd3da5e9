"""Meshcat replays of closed-loop rover runs for the report, and the live view of one state.

A replay shows several policies driving the same run side by side (the best learned list, the
best fixed list and Green–Kelly): the terrain as a coloured mesh, the start and the goal
marked, and for each policy its rover moving pose by pose, the trajectories it costed at every
step (thin) and the one it followed (thick) and its trail, in its colour (the page draws
these from each distinct path stored once, :mod:`toolbox.report.stepped_paths`, which keeps a
run of 150 steps at N = 30 under 3 MB). The camera frames the whole run;
a caption and a legend are part of the page. The file opens from disk
(:class:`toolbox.report.meshcat.Canvas`). :func:`serve_environment` shows one rover state live
(``python -m toolbox.view``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolbox.navigation.domain import RoverState
from toolbox.report.meshcat import (BLUE, CameraView, Canvas, Colour, Key, fit_distance, overlay,
                                    polyline_segments)
from toolbox.report.stepped_paths import SteppedPaths, animate_clock, stepped_paths_html

GOAL_COLOUR: Colour = (1.0, 0.85, 0.0, 1.0)
START_COLOUR: Colour = (1.0, 1.0, 1.0, 1.0)
BEST_COLOUR: Colour = (1.0, 0.85, 0.0, 1.0)
OUTCOMES = {"goal": "reaches the goal in", "stuck": "is stuck (every costed path lethal) after",
            "step_limit": "hits the step limit after"}


@dataclass(frozen=True)
class Drive:
    """One policy's drive in a recorded run: ``poses`` ``(T, 3)`` (x, y, heading) before each
    step and at the end, ``candidates[t]`` ``(N, S, 2)`` the trajectories costed at step t and
    ``chosen[t]`` the index (into them) of the one followed; ``summary`` says how it ended."""

    label: str
    colour: Colour
    poses: np.ndarray
    candidates: Sequence[np.ndarray]
    chosen: Sequence[int]
    summary: str = ""


@dataclass(frozen=True)
class RoverRun:
    """Plain data of one recorded run: the terrain as a coloured mesh (``ground_vertices``
    ``(3, V)``, ``ground_faces`` ``(3, M)``, ``ground_colours`` ``(3, V)`` RGB in [0, 1]), the
    drives of the policies compared, the start pose and the goal point."""

    ground_vertices: np.ndarray
    ground_faces: np.ndarray
    ground_colours: np.ndarray
    drives: Sequence[Drive]
    start: np.ndarray
    goal: np.ndarray
    title: str = ""
    caption: Sequence[str] = field(default_factory=tuple)
    seconds_per_step: float = 0.25


def run_camera(points_xy: np.ndarray, aspect: float = 4 / 3, shift_ndc: float = 0.2) -> CameraView:
    """A camera south of the run, looking down at 60°, far enough to see every point, moved
    so the run's middle sits ``shift_ndc`` right of the window's centre (clear of a caption)."""
    pts = np.column_stack([points_xy, np.zeros(len(points_xy))])
    focus = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    direction = np.array([0.0, -np.cos(np.radians(60.0)), np.sin(np.radians(60.0))])
    distance = max(fit_distance(focus, direction, pts, aspect, margin=0.8), 8.0)
    return CameraView(focus + distance * direction, focus).shifted(shift_ndc, aspect)


def _lit(colours: np.ndarray) -> np.ndarray:
    """Map colours brightened for meshcat's dim lights (the overhead image is dark)."""
    return np.sqrt(np.clip(colours, 0.0, 1.0))


def _markers(canvas: Canvas, start: np.ndarray, goal: np.ndarray) -> None:
    canvas.cylinder("markers/start", 0.8, 0.2, START_COLOUR)
    canvas.place("markers/start", [float(start[0]), float(start[1]), 0.1])
    canvas.cylinder("markers/goal", 1.0, 0.3, GOAL_COLOUR)
    canvas.place("markers/goal", [float(goal[0]), float(goal[1]), 0.15])
    canvas.cylinder("markers/goal_pole", 0.08, 4.0, GOAL_COLOUR)
    canvas.place("markers/goal_pole", [float(goal[0]), float(goal[1]), 2.0])


def record_rover_run(run: RoverRun, path: str | Path) -> Path:
    """Write one run as a self-contained meshcat HTML file; return its path."""
    canvas = Canvas()
    points = np.vstack([run.start[None, :2], run.goal[None, :2], *[d.poses[:, :2] for d in run.drives]])
    view = run_camera(points)
    canvas.camera(view.position, view.target)
    canvas.hide_grid()
    canvas.coloured_mesh("terrain", run.ground_vertices, run.ground_faces, _lit(run.ground_colours))
    _markers(canvas, run.start, run.goal)
    for k, drive in enumerate(run.drives):
        canvas.box(f"drives/{k}/rover", (2.4, 1.5, 0.8), drive.colour)
    canvas.start_recording(frames_per_second=1.0 / run.seconds_per_step)
    for k, drive in enumerate(run.drives):
        for t, pose in enumerate(drive.poses):
            canvas.place(f"drives/{k}/rover", [float(pose[0]), float(pose[1]), 0.4], yaw_rad=float(pose[2]),
                         time_s=t * run.seconds_per_step)
    animate_clock(canvas, max(len(d.poses) for d in run.drives) - 1, run.seconds_per_step)
    canvas.finish_recording()
    keys = [Key(f"{d.label}{': ' + d.summary if d.summary else ''}", d.colour) for d in run.drives]
    keys += [Key("start", START_COLOUR, "box"), Key("goal", GOAL_COLOUR, "box")]
    labels = [("start", (*run.start[:2], 0.3), (0.3, 0.3, 0.3, 1.0)), ("goal", (*run.goal[:2], 4.2), (0.6, 0.5, 0.0, 1.0))]
    labels += [(d.label, f"drives/{k}/rover", d.colour) for k, d in enumerate(run.drives)]
    movers = [SteppedPaths(d.colour, d.poses, d.candidates, d.chosen, lift=0.1 + 0.04 * k)
              for k, d in enumerate(run.drives)]
    return canvas.write_html(path, overlay(run.title or "closed-loop run", run.caption, keys, labels, lift_m=1.5)
                             + stepped_paths_html(movers))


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
        self.features = getattr(policy, "features", "F")

    def __call__(self, features, n_slots):
        order = np.asarray(self.policy(features, n_slots)).ravel()
        self.orders.append(order[: self.n_slots])
        return order


class _FixedOrder:
    """A policy that returns the same order at every step (it reads no per-action features)."""

    features = "X"

    def __init__(self, order: np.ndarray):
        self.order = np.asarray(order)

    def __call__(self, features, n_slots):
        return self.order


def drive(domain, index: int, policies: Mapping[str, object], n_slots: int,
          colours: Mapping[str, Colour], labels: Mapping[str, str] | None = None) -> tuple[dict, list[Drive]]:
    """Drive test run ``index`` with each policy (name → policy) at budget ``n_slots``,
    recording what each costed at every step. Returns the run's record and one
    :class:`Drive` per policy."""
    recorders = {name: _Recorder(p, n_slots) for name, p in policies.items()}
    runs = domain.closed_loop("test", [index], recorders, n_slots, record_paths=True, builtins=())
    run = runs["runs"][0]
    drives = []
    for name, recorder in recorders.items():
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
        summary = f"{OUTCOMES.get(result['status'], result['status'])} {result['steps']} steps, traversal cost " \
                  f"{result['traversal_cost']:.1f}"
        drives.append(Drive((labels or {}).get(name, name), colours[name], poses, candidates, chosen, summary))
    return run, drives


def serve_environment(domain, environment: RoverState) -> object:
    """Show one rover state live: the map as a ground mesh, the goal, the rover, and its
    library's paths from the state (blue; the cheapest gold). Returns the live Meshcat
    (``.web_url()``; keep it alive while serving)."""
    canvas = Canvas()
    terrain = domain.terrain(environment.split, environment.map_index)
    vertices, faces, colours = ground_mesh(terrain)
    canvas.hide_grid()
    canvas.coloured_mesh("terrain", vertices, faces, _lit(colours))
    pose = np.asarray(environment.pose, dtype=float)
    goal = np.asarray(environment.goal_m, dtype=float)
    _markers(canvas, pose, goal)
    canvas.box("rover", (1.4, 0.9, 0.6), (0.15, 0.15, 0.15, 1.0))
    canvas.place("rover", [float(pose[0]), float(pose[1]), 0.3], yaw_rad=float(pose[2]))
    everything = np.arange(domain.library.n_paths)
    paths = domain.candidate_paths_m(environment, everything)
    start, end = polyline_segments(paths, 0.1)
    canvas.segments("library", start, end, 1.0, BLUE)
    costs = np.array([e.cost for e in domain.evaluate(environment, domain.action_ids())])
    best = paths[int(np.argmin(costs))]
    canvas.tube("cheapest", np.column_stack([best, np.full(len(best), 0.2)]), 0.12, BEST_COLOUR)
    view = run_camera(np.vstack([pose[None, :2], goal[None], paths.reshape(-1, 2)]), shift_ndc=0.0)
    canvas.camera(view.position, view.target)
    return canvas.meshcat
