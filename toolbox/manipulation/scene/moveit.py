"""Scenes from MoveIt problem files (``domain.scenes: {kind: moveit_problems}``), e.g. the
MotionBenchMaker benchmark: one environment per problem.

The problems of each family are shuffled once (from ``split_seed`` and the family's name, so
the split is the same on any machine and whatever other families are listed) and cut into
train and test; a split's environments take the families in turn. A problem becomes a
:class:`~toolbox.manipulation.scene.procedural.Scene`: its obstacles (boxes, cylinders, spheres with
their poses), its start and goal for the robot's planned joints (by name), no target box.
A start or goal value at most ``LIMIT_ROUNDING`` (1e-5) outside its joint limit (a file that
rounds ±π past a limit of ±3.14159) is moved onto the limit, said once in the log; further
out is one error naming the request file, the joint, its value and limits.
"""

from __future__ import annotations

import functools
import logging
import zlib
from pathlib import Path

import numpy as np

from toolbox.domain import ConfigError
from toolbox.manipulation.robot.configuration import LIMIT_ROUNDING, onto_limits
from toolbox.manipulation.scene.obstacles import Box, Cylinder, Obstacle, Sphere
from toolbox.manipulation.scene.config import MoveItProblems
from toolbox.manipulation.scene.procedural import Scene


def _folder(source: MoveItProblems) -> tuple[Path, list[str]]:
    """The problems folder and its families (its sub-folders), listed within bounds."""
    from toolbox.manipulation.robot.plant import resolve_reference
    from toolbox.safe_files import FileProblem, list_folder

    folder = resolve_reference(source.problems)
    try:
        names = list_folder(folder, "problem folder")
    except FileProblem as problem:
        raise ConfigError(("scenes", "problems"), str(problem)) from None
    return folder, [name for name in names if (folder / name).is_dir()]


@functools.cache
def _family(folder: str, family: str):
    from toolbox.datasets import family_files

    return family_files(Path(folder) / family)


@functools.lru_cache(maxsize=64)
def _read(files):
    return files.read()


def split_problems(source: MoveItProblems) -> dict[str, list]:
    """The problems' files of each split, families in turn (see the module docstring); a
    problem is read when its environment is built."""
    folder, known = _folder(source)
    for key in ("train_families", "test_families"):
        for family in getattr(source, key):
            if family not in known:
                raise ConfigError(("scenes", key), f"no family {family!r} in {folder}; it has "
                                  f"{', '.join(known)}")
    per_split: dict[str, list[list]] = {"train": [], "test": []}
    for family in dict.fromkeys((*source.train_families, *source.test_families)):
        problems = _family(str(folder), family)
        seed = np.random.SeedSequence([source.split_seed, zlib.crc32(family.encode())])
        order = np.random.default_rng(seed).permutation(len(problems))
        shuffled = [problems[i] for i in order]
        in_train, in_test = family in source.train_families, family in source.test_families
        cut = int(round(source.train_fraction * len(shuffled))) if in_train and in_test else (
            len(shuffled) if in_train else 0)
        if in_train:
            per_split["train"].append(shuffled[:cut])
        if in_test:
            per_split["test"].append(shuffled[cut:])
    return {split: _interleave(lists) for split, lists in per_split.items()}


def _interleave(lists: list[list]) -> list:
    out = []
    for i in range(max((len(items) for items in lists), default=0)):
        out.extend(items[i] for items in lists if i < len(items))
    return out


def shapes(problem, world_frames: tuple[str, ...]) -> tuple[Obstacle, ...]:
    """The problem's obstacles as the toolbox's shapes, in the world frame."""
    out: list[Obstacle] = []
    for k, o in enumerate(problem.obstacles):
        if o.frame_id not in world_frames:
            raise ConfigError(("scenes", "world_frames"), f"{problem.scene_file}: object "
                              f"{o.object_id!r} is in frame {o.frame_id!r}; list it in "
                              "scenes.world_frames if it is the world frame")
        name = f"{o.object_id}_{k}" if o.object_id else f"object_{k}"
        position = tuple(float(x) for x in o.position)
        if o.kind == "box":
            out.append(Box(name, position, tuple(o.size), quaternion_wxyz=o.quaternion_wxyz))
        elif o.kind == "cylinder":
            out.append(Cylinder(name, position, o.radius, o.height, o.quaternion_wxyz))
        else:
            out.append(Sphere(name, position, o.radius))
    return tuple(out)


def scene_of_problem(problem, split: str, index: int, kin, robot, world_frames,
                     q_start=None, q_goal=None) -> Scene:
    """The scene of one problem for the robot's planned joints (by name); ``q_start`` and
    ``q_goal`` replace the request's when given."""
    names = kin.joint_names
    try:  # the file's values are reconciled with the limits; values given in place are the caller's
        q_start = _reconciled(problem, "start", problem.start_positions(names), kin) if q_start is None else q_start
        q_goal = _reconciled(problem, "goal", problem.goal_positions(names), kin) if q_goal is None else q_goal
    except ValueError as error:
        if isinstance(error, ConfigError):
            raise
        raise ConfigError(("robot", "joints"), str(error)) from None
    frames = (*world_frames, *((robot.base_link,) if robot.base_link else ()))
    return Scene(split=split, index=index, family=problem.family,
                 boxes=shapes(problem, frames), target=None, q_start=q_start, q_goal=q_goal,
                 p_pregrasp_m=tuple(float(x) for x in kin.tool_positions(q_goal[None])[0]),
                 details=(("problem", float(problem.index)),), robot_model=robot.model)


def _reconciled(problem, which: str, q: np.ndarray, kin) -> np.ndarray:
    """``q`` on the joint limits where a problem file misses them by rounding (said once per
    process in the log); one located error where it misses them by more."""
    q, moved, far = onto_limits(kin, q)
    where = problem.request_file or problem.name
    if far:
        raise ConfigError(("scenes",), f"{where}: the {which} is outside the robot's joint limits: {far} "
                          f"(more than the {LIMIT_ROUNDING:g} of rounding that is reconciled)")
    if moved and not _SAID:
        _SAID.append(where)
        logging.getLogger("toolbox").warning("%s: the %s: %s; further such values are moved silently",
                                             where, which, moved)
    return q


_SAID: list[str] = []  # the first problem file whose values were moved onto the limits


def problem_scene(source: MoveItProblems, split: str, index: int, kin, robot) -> Scene:
    """Environment ``index`` of ``split``."""
    problems = split_problems(source)[split]
    if index >= len(problems):
        raise ConfigError(("scenes",), f"the {split} split has {len(problems)} problems; "
                          f"environment {index} does not exist")
    return scene_of_problem(_read(problems[index]), split, index, kin, robot, source.world_frames)


__all__ = ["problem_scene", "scene_of_problem", "shapes", "split_problems"]
