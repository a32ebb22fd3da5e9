"""MotionBenchMaker / MoveIt problems as plain data: obstacles, a start and a joint-space goal.

A problem is two YAML files: a MoveIt *planning scene* (``sceneNNNN.yaml``) whose
``world.collision_objects`` are the obstacles, and a *motion-plan request*
(``requestNNNN.yaml``) with ``start_state.joint_state`` and ``goal_constraints[0].joint_constraints``.
Conventions, as MoveIt writes them and as this reader returns them:

* a box's ``dimensions`` are its full sizes ``[x, y, z]``; a cylinder's ``[height, radius]``
  (its axis is the primitive's z); a sphere's ``[radius]``; ``type`` is a name or the
  ``shape_msgs/SolidPrimitive`` code (1 box, 2 sphere, 3 cylinder); cones, meshes and planes are
  "unsupported shape" errors;
* an orientation is a quaternion ``[x, y, z, w]`` (or a mapping with those keys); it is
  normalized and returned as :attr:`Obstacle.quaternion_xyzw` (Drake's ``Quaternion`` takes
  :attr:`Obstacle.quaternion_wxyz`);
* an object's optional ``pose`` (newer MoveIt) is the object's frame and its
  ``primitive_poses`` are relative to it: the primitive's pose is ``pose ∘ primitive_pose``;
  without ``pose`` the primitive poses are in ``header.frame_id`` (``""``: the planning frame);
* every primitive of an object is one :class:`Obstacle`; ``operation`` must be ADD (0).

Bad input raises :class:`ProblemError` (a :class:`~toolbox.scenario.ScenarioError`, so a
``ValueError``) with one line ``FILE:LINE:COL: dotted.key: problem``; files are read by the
project's bounded YAML reader (:func:`toolbox.scenario.reading.read_yaml`), and every value is
checked against the limits of :mod:`toolbox.datasets.moveit_file` (finite, of a sane size, at
most :data:`~toolbox.datasets.moveit_file.MAX_PRIMITIVES` primitives) as it is taken.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolbox.datasets.moveit_file import MAX_JOINT_VALUE, MAX_PRIMITIVES, ProblemError, ProblemFile
from toolbox.scenario.reading import line, shown
from toolbox.safe_files import FileProblem, list_folder

KINDS = {"box": 3, "cylinder": 2, "sphere": 1}
"""The supported primitive kinds and how many ``dimensions`` each has."""
_TYPE_CODES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}  # shape_msgs/SolidPrimitive
_ADD = (0, "0", "\x00", "add", "ADD")  # moveit_msgs/CollisionObject.ADD
_UNSUPPORTED = ("meshes", "planes")
_NUMBERED = re.compile(r"(scene|request)(\d+)\.yaml")


@dataclass(frozen=True)
class Obstacle:
    """One primitive of a collision object, posed in the object's ``frame_id``.

    ``size`` (box: full extents x, y, z), ``height`` and ``radius`` (cylinder), ``radius``
    (sphere) are in meters; the fields a kind does not have are None.
    """

    kind: str
    position: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]
    object_id: str
    frame_id: str = ""
    size: tuple[float, float, float] | None = None
    height: float | None = None
    radius: float | None = None

    @property
    def quaternion_wxyz(self) -> tuple[float, float, float, float]:
        x, y, z, w = self.quaternion_xyzw
        return (w, x, y, z)

    def transform(self) -> np.ndarray:
        """The 4x4 homogeneous pose of the primitive in ``frame_id`` (``X_FP``)."""
        out = np.eye(4)
        out[:3, :3] = _rotation(np.array(self.quaternion_xyzw))
        out[:3, 3] = self.position
        return out


@dataclass(frozen=True)
class MoveItProblem:
    """A start, a joint-space goal and the obstacles of one MoveIt problem (radians, meters).

    ``start`` holds every joint of the request's start state (fingers too); ``goal`` the joints
    of ``goal_constraints[0]``, in the file's order (see :attr:`joint_names`).
    """

    name: str
    family: str
    index: int
    obstacles: tuple[Obstacle, ...]
    start: dict[str, float] = field(hash=False)
    goal: dict[str, float] = field(hash=False)
    group: str = ""
    scene_file: str = ""
    request_file: str = ""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The goal's joints: the ones a planner moves."""
        return tuple(self.goal)

    def start_positions(self, joint_names=None) -> np.ndarray:
        return self._positions(self.start, "start", joint_names)

    def goal_positions(self, joint_names=None) -> np.ndarray:
        return self._positions(self.goal, "goal", joint_names)

    def _positions(self, values: dict, which: str, joint_names) -> np.ndarray:
        names = self.joint_names if joint_names is None else tuple(joint_names)
        missing = [n for n in names if n not in values]
        if missing:
            raise ValueError(f"{self.name}: the {which} has no joint {missing[0]!r}; it has "
                             f"{', '.join(values)}")
        return np.array([values[n] for n in names], dtype=float)


def read_problem(scene_yaml, request_yaml, *, family: str | None = None,
                 index: int | None = None) -> MoveItProblem:
    """One problem from its scene and request files.

    ``family`` defaults to the scene's folder name, ``index`` to the number in its file name
    (``scene0042.yaml`` → 42; 0 if it has none).
    """
    scene, request = ProblemFile(scene_yaml), ProblemFile(request_yaml)
    family = scene.path.parent.name if family is None else family
    if index is None:
        match = _NUMBERED.fullmatch(scene.path.name)
        index = int(match[2]) if match else 0
    start, goal = _joints(request)
    group = request.value(["group_name"], str, "")
    return MoveItProblem(name=f"{family}_{index:04d}", family=family, index=index,
                         obstacles=_obstacles(scene), start=start, goal=goal, group=group,
                         scene_file=str(scene.path), request_file=str(request.path))


@dataclass(frozen=True)
class ProblemFiles:
    """Where one problem's two files are, before they are read (listing a folder is cheap,
    reading its files is not: a run reads only the problems it evaluates)."""

    family: str
    index: int
    scene_file: Path
    request_file: Path

    @property
    def name(self) -> str:
        return f"{self.family}_{self.index:04d}"

    def read(self) -> MoveItProblem:
        return read_problem(self.scene_file, self.request_file, family=self.family,
                            index=self.index)


def family_files(folder) -> list[ProblemFiles]:
    """The ``sceneNNNN.yaml`` + ``requestNNNN.yaml`` pairs of ``folder``, by index, unread."""
    folder = Path(folder)
    try:
        names = list_folder(folder, "problem folder")
    except FileProblem as problem:
        message = "not a folder of sceneNNNN.yaml and requestNNNN.yaml files" + (
            f" ({problem.kind})" if problem.kind else "")
        if problem.kind is None and not problem.missing:  # unreadable, or too many entries
            message = problem.message
        raise ProblemError(line(f"{folder}:1:1", message)) from None
    numbered: dict[str, dict[str, Path]] = {"scene": {}, "request": {}}
    for name in names:
        if match := _NUMBERED.fullmatch(name):
            numbered[match[1]][match[2]] = folder / name
    scenes, requests = numbered["scene"], numbered["request"]
    if not scenes:
        raise ProblemError(line(f"{folder}:1:1", "no sceneNNNN.yaml files in this folder"))
    for number in sorted(set(scenes) ^ set(requests)):
        have, want = ("scene", "request") if number in scenes else ("request", "scene")
        raise ProblemError(line(f"{folder / f'{want}{number}.yaml'}:1:1", "problem file not found "
                                f"({have}{number}.yaml has no {want})"))
    return [ProblemFiles(folder.name, int(n), scenes[n], requests[n])
            for n in sorted(scenes, key=lambda n: (int(n), n))]


def read_family(folder) -> list[MoveItProblem]:
    """Every ``sceneNNNN.yaml`` + ``requestNNNN.yaml`` pair of ``folder``, by index, read."""
    return [files.read() for files in family_files(folder)]


# --- the request -----------------------------------------------------------------------------
def _joints(request: ProblemFile) -> tuple[dict[str, float], dict[str, float]]:
    state = ["start_state", "joint_state"]
    names = request.value(state + ["name"], list)
    positions = request.value(state + ["position"], list)
    if len(positions) != len(names):
        raise request.error(state + ["position"], f"{len(positions)} positions for {len(names)} joint names")
    start = _named(request, state + ["name"], names, [request.number(state + ["position", i], MAX_JOINT_VALUE)
                                                      for i in range(len(names))])
    goals = request.value(["goal_constraints"], list)
    if not goals:
        raise request.error(["goal_constraints"], "no goal (an empty list)")
    first = ["goal_constraints", 0]
    request.value(first, dict)
    for kind in ("position_constraints", "orientation_constraints", "visibility_constraints"):
        if request.value(first + [kind], list, []):
            raise request.error(first + [kind], "only joint-space goals (joint_constraints) are supported")
    constraints = request.value(first + ["joint_constraints"], list)
    if not constraints:
        raise request.error(first + ["joint_constraints"], "no joint constraints (an empty list)")
    keys = [first + ["joint_constraints", i] for i in range(len(constraints))]
    for key in keys:
        request.value(key, dict)
    goal = _named(request, None, [request.value(k + ["joint_name"], str) for k in keys],
                  [request.number(k + ["position"], MAX_JOINT_VALUE) for k in keys], keys)
    for key, name in zip(keys, goal):
        if name not in start:
            raise request.error(key + ["joint_name"], f"{shown(name)} is not a joint of the start "
                                "state (start_state.joint_state.name)")
    return start, goal


def _named(file: ProblemFile, names_key, names: list, values: list, keys=None) -> dict[str, float]:
    out: dict[str, float] = {}
    for i, name in enumerate(names):
        key = names_key + [i] if keys is None else keys[i] + ["joint_name"]
        if not isinstance(name, str) or not name:
            raise file.error(key, f"expected a joint name; found {shown(name)}")
        if name in out:
            raise file.error(key, f"duplicate joint name {shown(name)}")
        out[name] = values[i]
    return out


# --- the scene -------------------------------------------------------------------------------
def _obstacles(scene: ProblemFile) -> tuple[Obstacle, ...]:
    scene.value(["world"], dict)
    objects = scene.value(["world", "collision_objects"], list, [])
    out = []
    for i in range(len(objects)):
        key = ["world", "collision_objects", i]
        scene.value(key, dict)
        object_id = scene.value(key + ["id"], str)
        frame_id = scene.value(key + ["header", "frame_id"], str, "") if "header" in objects[i] else ""
        operation = objects[i].get("operation", 0)
        if operation not in _ADD or isinstance(operation, bool):
            raise scene.error(key + ["operation"], f"operation {shown(operation)} is not supported: "
                              "only ADD (0); a problem's scene is a whole scene, not a diff")
        for name in _UNSUPPORTED:
            if objects[i].get(name):
                raise scene.error(key + [name], f"unsupported shape: {name} (only the primitives "
                                  f"{', '.join(KINDS)} are)")
        p_FO, q_FO = scene.pose(key + ["pose"]) if "pose" in objects[i] else (np.zeros(3), np.array([0, 0, 0, 1.0]))
        primitives = scene.value(key + ["primitives"], list, [])
        poses = scene.value(key + ["primitive_poses"], list, [])
        if len(poses) != len(primitives):
            raise scene.error(key + ["primitive_poses"], f"{len(poses)} poses for {len(primitives)} primitives")
        if len(out) + len(primitives) > MAX_PRIMITIVES:
            raise scene.error(key + ["primitives"], f"the scene holds more than {MAX_PRIMITIVES} primitives, "
                              "the most one scene may (the collision checker keeps every pair of obstacles)")
        for j in range(len(primitives)):
            shape = _shape(scene, key + ["primitives", j])
            p_OP, q_OP = scene.pose(key + ["primitive_poses", j])
            p_FP = p_FO + _rotation(q_FO) @ p_OP
            q_FP = _normalized(_multiply(q_FO, q_OP))
            out.append(Obstacle(position=tuple(map(float, p_FP)), quaternion_xyzw=tuple(map(float, q_FP)),
                                object_id=object_id, frame_id=frame_id, **shape))
    return tuple(out)


def _shape(scene: ProblemFile, key: list) -> dict:
    scene.value(key, dict)
    kind = scene.value(key + ["type"], (str, int))
    kind = _TYPE_CODES.get(kind, kind) if isinstance(kind, int) and not isinstance(kind, bool) else kind
    if kind not in KINDS:
        raise scene.error(key + ["type"], f"unsupported shape {shown(kind)} (supported: {', '.join(KINDS)})")
    dimensions = scene.value(key + ["dimensions"], list)
    if len(dimensions) != KINDS[kind]:
        raise scene.error(key + ["dimensions"], f"a {kind} has {KINDS[kind]} dimensions "
                          f"({ {'box': '[x, y, z]', 'cylinder': '[height, radius]', 'sphere': '[radius]'}[kind]}); "
                          f"found {len(dimensions)}")
    sizes = [scene.size(key + ["dimensions", i]) for i in range(len(dimensions))]
    if kind == "box":
        return {"kind": kind, "size": tuple(sizes)}
    if kind == "cylinder":
        return {"kind": kind, "height": sizes[0], "radius": sizes[1]}
    return {"kind": kind, "radius": sizes[0]}


def _multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product ``a ⊗ b`` of quaternions in ``[x, y, z, w]`` order."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _normalized(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


def _rotation(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion ``[x, y, z, w]``."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
