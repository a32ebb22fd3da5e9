"""One planning query from files, for ``toolbox.plan`` and ``Planner.plan``: a MoveIt planning
scene and motion-plan request (MotionBenchMaker's format) make one environment, with the
start and goal checked before anything is planned; and a meshcat recording of what the query
did.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolbox.manipulation.problem_scenes import scene_of_problem
from toolbox.manipulation.scene_config import MoveItProblems
from toolbox.manipulation.scenes import Scene

def _joints(name: str, value, n: int) -> np.ndarray:
    q = np.asarray(value, dtype=float).ravel()
    if q.shape != (n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"The {name!r} parameter must be {n} finite joint positions. Got {value!r}.")
    return q


def query_scene(domain, files: list[str], start=None, goal=None) -> Scene:
    """The environment of ``files``: ``[scene.yaml, request.yaml]`` (MoveIt format; ``start``
    and ``goal`` override the request's), or one SDFormat / model-directive scene file
    (``start`` and ``goal`` needed). ``ValueError`` naming the parameter when the start or goal
    is outside the joint limits or in collision, or the files are neither."""
    from toolbox.datasets import read_problem
    from toolbox.manipulation.scene_config import SCENE_SUFFIXES

    if len(files) == 1 and str(files[0]).endswith(SCENE_SUFFIXES):
        return _checked(domain, _scene_file_query(domain, str(files[0]), start, goal))
    if len(files) != 2:
        raise ValueError("The 'files' parameter must be [SCENE.yaml, REQUEST.yaml] (a MoveIt "
                         "planning scene and a motion-plan request) or one SDFormat (.sdf) or "
                         f"model-directive (.dmd.yaml) scene file. Got {len(files)} file(s).")
    problem = read_problem(*files)
    n = domain._kin.n_joints
    scene = scene_of_problem(problem, "query", 0, domain._kin, domain.config.robot,
                             MoveItProblems().world_frames,
                             None if start is None else _joints("start", start, n),
                             None if goal is None else _joints("goal", goal, n))
    return _checked(domain, scene)


def _scene_file_query(domain, path: str, start, goal) -> Scene:
    """One scene file's obstacles (as ``scenes: {kind: scene_files}`` reads them) with the
    given start and goal."""
    from pathlib import Path

    from toolbox.manipulation.scene_files import scene_of_file

    n = domain._kin.n_joints
    if start is None or goal is None:
        raise ValueError(f"A scene file holds no start or goal: give both 'start' and 'goal' "
                         f"({n} joint positions each).")
    if not Path(path).is_file():
        raise ValueError(f"The scene file {path} does not exist.")
    return scene_of_file(str(Path(path).resolve()), "query", 0, _joints("start", start, n),
                         _joints("goal", goal, n), domain._kin, domain.config.robot)


def configuration_problem(kin, model, q: np.ndarray) -> tuple[str, str] | None:
    """What is wrong with configuration ``q`` in a scene's model, or None: ("outside the joint
    limits", which joint) or ("in collision", which bodies and how deep)."""
    names = kin.joint_names
    outside = np.flatnonzero((q < kin.q_lower - 1e-9) | (q > kin.q_upper + 1e-9))
    if outside.size:
        j = int(outside[0])
        return "outside the joint limits", (f"{names[j]} = {q[j]:.4g}, limits "
                                            f"[{kin.q_lower[j]:.4g}, {kin.q_upper[j]:.4g}]")
    if not model.checker.CheckConfigCollisionFree(q):
        clearance = model.checker.CalcRobotClearance(q, 0.0)
        d = np.asarray(clearance.distances())
        k = int(np.argmin(d)) if d.size else None
        other = None if k is None else model.plant.get_body(clearance.other_indices()[k])
        pair = "" if k is None else (  # an obstacle is the world's, whichever body holds it
            f"{model.plant.get_body(clearance.robot_indices()[k]).name()} and "
            f"{other.name() if other.model_instance() == model.arm else 'world'}, {1e3 * d[k]:.1f} mm")
        return "in collision", pair
    return None


#: how much nearer than its geometry reaches an obstacle is kept for a link (the checker's
#: obstacles are read from SDFormat text, which rounds a yaw-only box to 6 decimals)
NEAR_MARGIN_M = 1e-3


def check_model(domain, scene: Scene):
    """The checker model that answers whether the start and the goal are free: the scene's own,
    or, for a scene of more than :data:`~toolbox.manipulation.robot.ADDED_SHAPES_MAX`
    obstacles, one with only the obstacles that may touch the robot at the start or the goal.
    Every other obstacle lies farther from each link's origin than any of the link's collision
    geometry reaches (the certifier's bound on it), so the answers (in collision or not, which
    bodies, how deep) are those of the whole scene, for a model of a few obstacles."""
    import dataclasses

    from toolbox.manipulation.certify import arm_motion_bound
    from toolbox.manipulation.obstacles import signed_distance
    from toolbox.manipulation.robot import ADDED_SHAPES_MAX

    if len(scene.boxes) <= ADDED_SHAPES_MAX:
        return domain.scene_model(scene)
    kin = domain._kin
    reach = np.full(kin.n_joints + 1, -np.inf)  # per link: how far its geometry reaches
    for link, points, radius in arm_motion_bound(domain.config.robot).support:
        reach[link] = max(reach[link], float(np.linalg.norm(points, axis=1).max()) + radius)
    links = np.flatnonzero(np.isfinite(reach))
    poses = kin.link_poses(np.stack([scene.q_start, scene.q_goal]))
    d = signed_distance(poses[:, links][..., :3, 3], scene.obstacle_set())[0]  # (2, links, obstacles)
    near = np.any(d <= reach[links][None, :, None] + NEAR_MARGIN_M, axis=(0, 1))
    return domain.scene_model(dataclasses.replace(
        scene, boxes=tuple(b for b, keep in zip(scene.boxes, near) if keep)))


def _checked(domain, scene: Scene) -> Scene:
    """``scene`` once its start and goal are inside the joint limits and collision-free."""
    model = check_model(domain, scene)
    for name, q in (("start", scene.q_start), ("goal", scene.q_goal)):
        problem = configuration_problem(domain._kin, model, q)
        if problem is not None:
            what, detail = problem
            noun = "parameter" if what.startswith("outside") else "configuration"
            raise ValueError(f"The {name!r} {noun} is {what}" + (f": {detail}." if detail else "."))
    return scene


def diagram_scene(domain, diagram, start, goal) -> Scene:
    """The scene of a Drake ``RobotDiagram`` (plant + scene graph) that holds the bundle's robot
    and the obstacles: every proximity geometry that is not the robot's becomes an obstacle
    (boxes, cylinders, spheres and meshes as their convex hulls, with their poses in the
    diagram's default context)."""
    from toolbox.manipulation.geometry_obstacles import UnsupportedGeometry, proximity_obstacles

    kin = domain._kin
    plant = diagram.plant()
    missing = [j for j in kin.joint_names if not plant.HasJointNamed(j)]
    if missing:
        raise ValueError(f"The 'diagram' parameter's robot does not match the model's: it has no "
                         f"joint {missing[0]!r} (the model plans {', '.join(kin.joint_names)}).")
    robot = plant.GetJointByName(kin.joint_names[0]).model_instance()
    try:
        obstacles = proximity_obstacles(diagram, diagram.CreateDefaultContext(), (robot,))
    except ValueError as error:  # an unsupported shape, a mesh that is not a file or is flat
        if not isinstance(error, UnsupportedGeometry):
            raise ValueError(f"The 'diagram' parameter holds an obstacle that cannot be used: "
                             f"{error}") from None
        raise ValueError(f"The 'diagram' parameter holds a {error.shape} ({error.geometry}); "
                         "obstacles must be boxes, cylinders, spheres or meshes (their convex hull).") from None
    q_start, q_goal = _joints("start", start, kin.n_joints), _joints("goal", goal, kin.n_joints)
    return _checked(domain, Scene(
        split="query", index=0, family="diagram", boxes=obstacles, target=None,
        q_start=q_start, q_goal=q_goal,
        p_pregrasp_m=tuple(float(x) for x in kin.tool_positions(q_goal[None])[0]),
        robot_model=domain.config.robot.model))


def record_query(domain, scene: Scene, result, path: str | Path) -> Path:
    """A meshcat recording of one query: the listed seeds, the executed trajectory."""
    from toolbox.manipulation.recording import Episode, record_episode

    seeds = domain.seeds(scene)
    outcome = {a: a == result.action for a in result.tried}
    trajectory = result.trajectory if result.success else None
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
        executed_path=None if trajectory is None else domain.tool_path(trajectory),
        executed_succeeds=bool(result.success), title=f"Query ({scene.family})",
        caption=lines, robot=domain.config.robot)
    return record_episode(episode, path)


__all__ = ["check_model", "configuration_problem", "diagram_scene", "query_scene", "record_query"]
