"""Meshcat recordings of test episodes of the arm, and the live view of one scene.

A recording replays stored data only (no optimization): the scene (table, green target,
obstacles), the arm, the library's seeds as thin end-effector traces, the straight-line seed
(black) and its optimized result when it collides (red), the seeds a method chose drawn on top
as thick tubes in one colour per slot and numbered by slot, and the optimized trajectory the
arm executes (gold), timed at the joint speed limit, and spheres at the hand's start and goal.
The camera is placed from the scene's geometry (:func:`choose_camera`) so the arm, the target
and the routes are in view and no obstacle stands in the line of sight to the target and the
hand on its way; an obstacle that still does is drawn see-through (:func:`see_through`). The
viewer stays free to orbit. A caption and a legend are part of the page. The file opens from
disk (:class:`toolbox.report.meshcat.Canvas`); the arm is drawn light
(:mod:`toolbox.manipulation.report.arm_drawing`) and the animation has at most
:data:`MAX_FRAMES` frames, so a recording is 2.5-3 MB, most of it meshcat's viewer.
"""

from __future__ import annotations

import logging
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.planning import RobotDiagramBuilder

from toolbox.manipulation.report.arm_drawing import simplify_arm
from toolbox.manipulation.scene.obstacles import Box, Convex, Cylinder
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT, add_arm_and_scene
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.report.meshcat import RED, Canvas, CameraView, Colour, Key, fit_distance, overlay

LIBRARY: Colour = (0.35, 0.45, 0.75, 0.45)
STRAIGHT: Colour = (0.05, 0.05, 0.05, 1.0)
EXECUTED: Colour = (1.0, 0.78, 0.0, 1.0)
TARGET: Colour = (0.2, 0.7, 0.2, 1.0)  # the scene file's colour of the target box
OBSTACLE: Colour = (0.45, 0.5, 0.7, 1.0)
SLOTS: tuple[Colour, ...] = ((0.85, 0.1, 0.75, 1.0), (0.0, 0.6, 0.9, 1.0), (0.5, 0.25, 0.95, 1.0),
                             (0.55, 0.33, 0.15, 1.0), (1.0, 0.45, 0.55, 1.0), (0.2, 0.2, 0.45, 1.0))
"""One colour per slot of a chosen list (slot 1 first); none is green, gold, red or black."""
START: Colour = (1.0, 0.55, 0.0, 0.9)
GOAL: Colour = (0.55, 0.95, 0.1, 0.9)
"""Colours of the markers at the hand's start and goal."""
MARKER_RADIUS_M = 0.03
SEE_THROUGH = 0.25
"""Opacity of an obstacle that stands between the camera and the hand or the target."""
ASPECT = 4 / 3
"""The narrowest window the camera is placed for (width / height)."""
FPS = 15.0
MAX_FRAMES = 150
"""Frames of a recording's animation per second, and at most (each frame adds every moving
body's pose to the file; the viewer interpolates between frames)."""
MIN_DISTANCE_M = 1.5
"""The camera stays this far from the middle of the scene: the near links do not fill the view."""


@dataclass(frozen=True)
class Episode:
    """Plain data of one recorded test episode."""

    scene_sdf: str
    library_paths: Sequence[np.ndarray]  # (n, 3) tool paths of every library seed
    straight_path: np.ndarray  # (n, 3) tool path of the straight-line seed
    chosen_paths: Sequence[np.ndarray]  # tool paths of the seeds the method chose, in slot order
    trajectory: np.ndarray | None  # (T, joints) optimized trajectory to animate (None: the arm stays)
    failed_path: np.ndarray | None = None  # tool path of the optimized straight line, if it failed
    max_speed_rad_s: float = 1.0
    boxes: Sequence[Box] = ()  # the scene's obstacles (table, target, ...), for the camera
    executed_path: np.ndarray | None = None  # tool path of ``trajectory``
    executed_succeeds: bool = True  # whether ``trajectory`` is collision-free
    chosen_labels: Sequence[str] = ()  # legend text per chosen path (seed id and outcome)
    title: str = ""
    caption: Sequence[str] = field(default_factory=tuple)  # lines of the page's caption
    robot: RobotConfig = DEFAULT_ROBOT


def _timed(trajectory: np.ndarray, max_speed_rad_s: float, fps: float = FPS,
           max_frames: int = MAX_FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """Times of the waypoints when every joint moves at most ``max_speed_rad_s``, resampled
    at ``fps`` (fewer when the motion would take more than ``max_frames``; the viewer
    interpolates between frames)."""
    steps = np.abs(np.diff(trajectory, axis=0)).max(axis=1) / max_speed_rad_s
    t = np.concatenate([[0.0], np.cumsum(steps)])
    if t[-1] <= 0:
        return np.array([0.0]), trajectory[:1]
    grid = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    if len(grid) >= max_frames:
        grid = np.linspace(0.0, t[-1], max_frames)
    elif grid[-1] < t[-1] - 1e-9:  # the last frame is the end of the motion
        grid = np.append(grid, t[-1])
    q = np.column_stack([np.interp(grid, t, trajectory[:, j]) for j in range(trajectory.shape[1])])
    return grid, q


def bounding_box(obstacle) -> Box:
    """The obstacle itself if it is a box turned about z; else its world-axis-aligned bounding
    box (the camera's line-of-sight tests work on boxes turned about z)."""
    if isinstance(obstacle, Box) and obstacle.is_yaw_only:
        return obstacle
    R = obstacle.rotation()
    if isinstance(obstacle, Box):
        half = 0.5 * np.asarray(obstacle.size_m)
    elif isinstance(obstacle, Cylinder):  # along its local z
        half = np.array([obstacle.radius_m, obstacle.radius_m, 0.5 * obstacle.length_m])
    elif isinstance(obstacle, Convex):  # its hull's vertices, in the world
        points = np.asarray(obstacle.vertices_m) @ R.T + np.asarray(obstacle.center_m)
        lo, hi = points.min(axis=0), points.max(axis=0)
        return Box(obstacle.name, tuple(float(x) for x in 0.5 * (lo + hi)),
                   tuple(float(x) for x in np.maximum(hi - lo, 1e-6)))
    else:
        half = np.full(3, obstacle.radius_m)
    extent = np.abs(R) @ half
    return Box(obstacle.name, tuple(obstacle.center_m), tuple(float(x) for x in 2 * extent))


def sight_blocked(camera: np.ndarray, points: np.ndarray, boxes: Sequence[Box],
                  shrink_m: float = 0.01, stop_short_m: float = 0.02) -> np.ndarray:
    """For each point ``(n, 3)``, whether the segment from ``camera`` to it passes through a box
    (boxes shrunk by ``shrink_m``; the segment stops ``stop_short_m`` before the point, so a
    point on a surface is not hidden by its own box)."""
    points = np.atleast_2d(np.asarray(points, float))
    if not len(boxes):
        return np.zeros(len(points), bool)
    d = points - camera
    length = np.linalg.norm(d, axis=1)
    t_end = np.clip(1.0 - stop_short_m / np.maximum(length, 1e-9), 0.0, 1.0)
    blocked = np.zeros(len(points), bool)
    for box in boxes:
        c, s = np.cos(box.yaw_rad), np.sin(box.yaw_rad)
        R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> box
        origin = R @ (camera - np.asarray(box.center_m))
        direction = d @ R.T
        half = np.maximum(0.5 * np.asarray(box.size_m) - shrink_m, 1e-4)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-half - origin) / direction
            t2 = (half - origin) / direction
        inside_slab = np.abs(origin) <= half
        lo = np.where(direction == 0, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
        hi = np.where(direction == 0, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
        enter, leave = lo.max(axis=1), hi.min(axis=1)
        blocked |= (enter <= leave) & (leave >= 0.0) & (enter <= t_end)
    return blocked


def choose_camera(boxes: Sequence[Box], points: np.ndarray, must_see: np.ndarray,
                  routes: np.ndarray | None = None, base: Sequence[float] = (0.0, 0.0, 0.0),
                  floor_z: float = 0.0) -> CameraView:
    """A camera that frames ``points`` (arm, target, hand; and ``routes`` nearer the edges)
    from a few candidate viewpoints around them: the one whose lines of sight to ``must_see``
    (target, hand) and to the other points cross the fewest boxes, preferring three-quarter
    views from behind the robot's base, from above, with the scene at an even depth."""
    points = np.asarray(points, float)
    routes = points if routes is None or not len(routes) else np.asarray(routes, float)
    focus = 0.5 * (points.min(axis=0) + points.max(axis=0))
    behind = np.arctan2(base[1] - focus[1], base[0] - focus[0])
    best, best_score = None, np.inf
    for elevation in np.radians([25.0, 40.0, 55.0, 70.0]):
        for turn in np.radians(np.arange(-180.0, 180.0, 30.0)):
            azimuth = behind + turn
            direction = np.array([np.cos(azimuth) * np.cos(elevation), np.sin(azimuth) * np.cos(elevation),
                                  np.sin(elevation)])
            distance = max(fit_distance(focus, direction, points, ASPECT, margin=0.6),
                           fit_distance(focus, direction, routes, ASPECT, margin=0.95), MIN_DISTANCE_M)
            position = focus + distance * direction
            if position[2] < floor_z + 0.05:
                continue
            if any(np.all(np.abs(_in_box(position, b)) <= 0.5 * np.asarray(b.size_m) + 0.05) for b in boxes):
                continue
            depth = CameraView(position, focus).project(points, ASPECT)[1]
            three_quarter = abs(abs(turn) - np.radians(45.0)) / np.pi
            score = (10.0 * sight_blocked(position, must_see, boxes).mean()
                     + sight_blocked(position, points, boxes).mean()
                     + 0.3 * three_quarter + 0.15 * abs(elevation - np.radians(55.0))
                     + 0.3 * (depth.max() / max(depth.min(), 1e-3) - 1.0))
            if score < best_score:
                best, best_score = CameraView(position, focus), score
    return best if best is not None else CameraView(focus + np.array([-1.5, -1.0, 1.2]), focus)


def _in_box(point: np.ndarray, box: Box) -> np.ndarray:
    c, s = np.cos(box.yaw_rad), np.sin(box.yaw_rad)
    p = np.asarray(point) - np.asarray(box.center_m)
    return np.array([c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2]])


def record_episode(episode: Episode, path: str | Path) -> Path:
    """Write one episode as a self-contained meshcat HTML file; return its path."""
    canvas, page = _show(episode, animate=True)
    return canvas.write_html(path, page)


def serve_episode(episode: Episode) -> str:
    """Show one episode live (the arm at its start) and return the Meshcat URL."""
    return _show(episode, animate=False)[0].web_url()


def serve_environment(domain, environment) -> Meshcat:
    """Show one scene live: the library's seeds as tool traces, the straight-line seed and the
    arm at its start. Returns the live Meshcat (``.web_url()``; keep it alive while serving)."""
    seeds = domain.seeds(environment)
    episode = Episode(
        scene_sdf=environment.to_sdf(), boxes=environment.boxes,
        library_paths=[domain.tool_path(s.waypoints) for s in seeds.library],
        straight_path=domain.tool_path(seeds.straight.waypoints), chosen_paths=[],
        trajectory=seeds.straight.waypoints, max_speed_rad_s=domain.config.max_speed_rad_s,
        title=f"{environment.key} ({environment.family})", robot=domain.config.robot,
        caption=[f"The {len(seeds.library)} library seeds and the straight-line seed of this scene, "
                 "the arm at its start."])
    return _show(episode, animate=False)[0].meshcat


def arm_points(trajectory: np.ndarray | None, samples: int = 8,
               robot: RobotConfig = DEFAULT_ROBOT) -> np.ndarray:
    """Link origins and the tool of the arm at ``samples`` configurations along a trajectory."""
    kin = arm_kinematics(robot)
    q = np.zeros((1, kin.n_joints)) if trajectory is None else np.asarray(trajectory, float)
    q = q[np.unique(np.linspace(0, len(q) - 1, samples).round().astype(int))]
    links = kin.link_poses(q)[:, 1:, :3, 3].reshape(-1, 3)
    return np.vstack([links, kin.tool_positions(q)])


def hand_path(episode: Episode) -> np.ndarray:
    """Where the hand goes: the executed trajectory's tool path, else the straight line's."""
    return np.asarray(episode.straight_path if episode.executed_path is None else episode.executed_path)


def must_see(episode: Episode, samples: int = 12) -> np.ndarray:
    """The points a recording's camera must see: the hand's start and goal, ``samples``
    points of its path, and the target's top."""
    path = hand_path(episode)
    straight = np.asarray(episode.straight_path)
    points = [straight[0], straight[-1], *path[np.unique(np.linspace(0, len(path) - 1, samples).round().astype(int))]]
    points += [np.array(b.center_m) + [0.0, 0.0, 0.5 * b.size_m[2]] for b in episode.boxes if b.name == "target"]
    return np.asarray(points)


def _scene_camera(episode: Episode) -> CameraView:
    boxes = [bounding_box(b) for b in episode.boxes]
    routes = [episode.straight_path, *episode.chosen_paths]
    if episode.executed_path is not None:
        routes.append(episode.executed_path)
    seen = must_see(episode)
    points = np.vstack([arm_points(episode.trajectory, robot=episode.robot), seen])
    table = next((b for b in boxes if b.name == "table"), None)
    floor = 0.0 if table is None else table.center_m[2] + 0.5 * table.size_m[2]
    obstacles = [b for b in boxes if b.name != "target"]
    view = choose_camera(obstacles, points, seen,
                         routes=np.vstack([np.asarray(r)[::3] for r in routes]), floor_z=floor)
    return view.shifted(0.2, ASPECT)


def _apex(path: np.ndarray, straight: np.ndarray) -> np.ndarray:
    """The point of a route farthest from the straight line's path (where its label goes)."""
    path, straight = np.asarray(path), np.asarray(straight)
    gaps = np.linalg.norm(path[:, None, :] - straight[None, :, :], axis=2).min(axis=1)
    return path[int(gaps.argmax())]


def _page(episode: Episode) -> str:
    keys = [Key(f"the {len(episode.library_paths)} library seeds", LIBRARY, "thin")] if episode.library_paths else []
    keys.append(Key("straight-line seed", STRAIGHT))
    if episode.failed_path is not None:
        keys.append(Key("straight line after optimization (collides)", RED))
    for i, _ in enumerate(episode.chosen_paths):
        label = episode.chosen_labels[i] if i < len(episode.chosen_labels) else ""
        keys.append(Key(f"slot {i + 1}{': ' + label if label else ''}", SLOTS[i % len(SLOTS)]))
    if episode.executed_path is not None:
        keys.append(Key("executed (optimized) trajectory" if episode.executed_succeeds
                        else "the arm's trajectory: slot 1 optimized (collides)", EXECUTED))
    if any(b.name == "target" for b in episode.boxes):
        keys.append(Key("target", TARGET, "box"))
    keys.append(Key("obstacles", OBSTACLE, "box"))
    keys += [Key("hand at start", START, "dot"), Key("hand at goal", GOAL, "dot")]
    labels = [(str(i + 1), _apex(p, episode.straight_path), SLOTS[i % len(SLOTS)])
              for i, p in enumerate(episode.chosen_paths)]
    labels += [("start", episode.straight_path[0], START), ("goal", episode.straight_path[-1], GOAL)]
    target = next((b for b in episode.boxes if b.name == "target"), None)
    if target is not None:
        labels.append(("target", np.array(target.center_m) + [0.0, 0.0, 0.5 * target.size_m[2]], TARGET))
    return overlay(episode.title or "test episode", episode.caption, keys, labels)


def _show(episode: Episode, animate: bool) -> tuple[Canvas, str]:
    """The episode in a Meshcat; Drake's complaints about the robot's visual meshes (a texture
    that the model's files lack) are not repeated for every recording."""
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)
    try:
        return _build_show(episode, animate)
    finally:
        drake_log.setLevel(level)


def _build_show(episode: Episode, animate: bool) -> tuple[Canvas, str]:
    with tempfile.TemporaryDirectory(prefix="toolbox_meshes_") as folder:
        return _build_show_in(episode, animate, Path(folder))


def _build_show_in(episode: Episode, animate: bool, folder: Path) -> tuple[Canvas, str]:
    canvas = Canvas()
    view = _scene_camera(episode)
    canvas.camera(view.position, view.target)
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    arm = add_arm_and_scene(plant, episode.scene_sdf, episode.robot)
    plant.Finalize()
    simplify_arm(plant, builder.scene_graph(), arm, folder)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder.builder(), builder.scene_graph(), canvas.meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="scene"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    # path names sort in drawing order (meshcat's static file replays them sorted)
    for i, p in enumerate(episode.library_paths):
        canvas.polyline(f"routes/1_library/seed_{i:02d}", p, 1.0, LIBRARY)
    canvas.tube("routes/2_straight_line_seed", episode.straight_path, 0.003, STRAIGHT)
    if episode.failed_path is not None:
        canvas.tube("routes/3_straight_line_optimized_collides", episode.failed_path, 0.003, RED)
    for i, p in enumerate(episode.chosen_paths):
        canvas.tube(f"routes/4_chosen/slot_{i + 1}", p, 0.006, SLOTS[i % len(SLOTS)])
    if episode.executed_path is not None:
        canvas.tube("routes/5_executed", episode.executed_path, 0.009, EXECUTED)
    for name, point, colour in (("start", episode.straight_path[0], START),
                                ("goal", episode.straight_path[-1], GOAL)):
        canvas.sphere(f"markers/{name}", MARKER_RADIUS_M, colour)
        canvas.place(f"markers/{name}", point)

    trajectory = episode.trajectory
    q0 = np.zeros(plant.num_positions(arm)) if trajectory is None else np.asarray(trajectory)[0]
    plant.SetPositions(plant_context, arm, q0)
    visualizer.ForcedPublish(vis_context)
    _see_through(canvas, episode, view)
    if trajectory is not None and animate:
        times, q = _timed(np.asarray(trajectory, dtype=float), episode.max_speed_rad_s)
        visualizer.StartRecording(set_transforms_while_recording=False)
        for t, qi in zip(times, q):
            context.SetTime(float(t))
            plant.SetPositions(plant_context, arm, qi)
            visualizer.ForcedPublish(vis_context)
        canvas.publish_recording_of(visualizer)
    return canvas, _page(episode)


def see_through(episode: Episode, view: CameraView) -> list[str]:
    """The obstacles that still stand between the camera and the target or the hand on its
    way (when no candidate viewpoint has a clear line of sight): the recording draws them
    translucent."""
    points = must_see(episode, samples=40)
    return [b.name for b in episode.boxes if b.name not in ("table", "target")
            and sight_blocked(view.position, points, [bounding_box(b)]).any()]


def _see_through(canvas: Canvas, episode: Episode, view: CameraView) -> None:
    match = re.search(r'<model name="([^"]+)"', episode.scene_sdf)
    if match is None:
        return
    for name in see_through(episode, view):
        canvas.opacity(f"scene/{match[1]}/obstacles/{match[1]}/{name}", SEE_THROUGH)
