"""Scenes from scene files (``domain.scenes: {kind: scene_files}``): SDFormat and Drake
model-directive files, one environment per entry of ``train`` / ``test``.

A file is parsed by Drake into a plant with no robot
(:func:`~toolbox.manipulation.scene.geometry.scene_file_obstacles`, cached per path
within a process); its box, cylinder, sphere and mesh (convex hull) collision geometries are
the scene's obstacles, at their poses in the default context.
The start and goal are the entry's own or the list's; :func:`checked_scene` refuses one of the
wrong length, outside the joint limits or in collision with one line at its key. The scene's
family (its group in the comparisons) is the file's name without its suffix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolbox.domain import ConfigError
from toolbox.manipulation.scene.config import SCENE_SUFFIXES, SceneFiles
from toolbox.manipulation.scene.procedural import Scene


def _family(path: str) -> str:
    name = Path(path).name
    return next((name[:-len(s)] for s in SCENE_SUFFIXES if name.endswith(s)), name)


def _configuration(source: SceneFiles, split: str, index: int, key: str, n_joints: int):
    """The entry's start or goal (``key``) and the loc it was written at."""
    entry = getattr(source, split)[index]
    own = getattr(entry, key)
    loc = ("scenes", split, index, key) if own is not None else ("scenes", key)
    value = own if own is not None else getattr(source, key)
    if len(value) != n_joints:
        raise ConfigError(loc, f"has {len(value)} values; the robot plans {n_joints} joints")
    return np.asarray(value, dtype=float), loc


def file_scene(source: SceneFiles, split: str, index: int, kin, robot) -> Scene:
    """Environment ``index`` of ``split`` (its start and goal not yet checked)."""
    entries = getattr(source, split)
    if index >= len(entries):
        raise ConfigError(("scenes", split), f"the {split} split has {len(entries)} scene "
                          f"files; environment {index} does not exist")
    q_start, _ = _configuration(source, split, index, "start_rad", kin.n_joints)
    q_goal, _ = _configuration(source, split, index, "goal_rad", kin.n_joints)
    try:
        return scene_of_file(entries[index].file, split, index, q_start, q_goal, kin, robot,
                             tuple(sorted(source.packages.items())))
    except ConfigError:  # located already (a package of scenes.packages)
        raise
    except ValueError as error:
        raise ConfigError(("scenes", split, index), str(error)) from None


def scene_of_file(path: str, split: str, index: int, q_start, q_goal, kin, robot,
                  packages: tuple = ()) -> Scene:
    """The scene of one scene file with the given start and goal (not yet checked);
    ``ValueError`` naming the file when Drake cannot read it or it holds an unusable shape."""
    from toolbox.manipulation.scene.geometry import UnsupportedGeometry, scene_file_obstacles

    try:
        obstacles = scene_file_obstacles(path, packages)
    except UnsupportedGeometry as error:
        raise ValueError(f"{path}: {error}") from None
    return Scene(split=split, index=index, family=_family(path), boxes=obstacles, target=None,
                 q_start=q_start, q_goal=q_goal,
                 p_pregrasp_m=tuple(float(x) for x in kin.tool_positions(q_goal[None])[0]),
                 robot_model=robot.model)


def checked_scene(domain, source: SceneFiles, split: str, index: int) -> Scene:
    """:func:`file_scene` once its start and goal are inside the limits and collision-free
    (the check of ``toolbox.plan``'s queries), else a :class:`ConfigError` at their key."""
    from toolbox.manipulation.scene.endpoints import check_model
    from toolbox.manipulation.robot.configuration import configuration_problem

    kin = domain._kin
    scene = file_scene(source, split, index, kin, domain.config.robot)
    model = check_model(domain, scene)
    for key in ("start_rad", "goal_rad"):
        q, loc = _configuration(source, split, index, key, kin.n_joints)
        problem = configuration_problem(kin, model, q)
        if problem is not None:
            what, detail = problem
            file = Path(getattr(source, split)[index].file).name
            raise ConfigError(loc, f"is {what} in {file} ({split} {index})"
                              + (f": {detail}" if detail else ""))
    return scene


def check_all(domain, source: SceneFiles) -> None:
    """Check every entry of both splits (each file parsed once, every start and goal)."""
    for split in ("train", "test"):
        for index in range(len(getattr(source, split))):
            checked_scene(domain, source, split, index)


__all__ = ["check_all", "checked_scene", "file_scene", "scene_of_file"]
