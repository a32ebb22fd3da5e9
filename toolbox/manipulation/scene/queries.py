"""One planning query from files, for ``toolbox.plan`` and ``Planner.plan``: a MoveIt planning
scene and motion-plan request (MotionBenchMaker's format) make one environment, with the
start and goal checked before anything is planned; and a meshcat recording of what the query
did.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolbox.manipulation.scene.moveit import scene_of_problem
from toolbox.manipulation.scene.config import MoveItProblems
from toolbox.manipulation.scene.procedural import Scene
from toolbox.manipulation.scene.endpoints import check_model
from toolbox.manipulation.robot.configuration import configuration_problem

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
    from toolbox.manipulation.scene.config import SCENE_SUFFIXES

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

    from toolbox.manipulation.scene.files import scene_of_file

    n = domain._kin.n_joints
    if start is None or goal is None:
        raise ValueError(f"A scene file holds no start or goal: give both 'start' and 'goal' "
                         f"({n} joint positions each).")
    if not Path(path).is_file():
        raise ValueError(f"The scene file {path} does not exist.")
    return scene_of_file(str(Path(path).resolve()), "query", 0, _joints("start", start, n),
                         _joints("goal", goal, n), domain._kin, domain.config.robot)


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
    from toolbox.manipulation.scene.geometry import UnsupportedGeometry, proximity_obstacles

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


__all__ = ["check_model", "configuration_problem", "diagram_scene", "query_scene", "record_query"]
