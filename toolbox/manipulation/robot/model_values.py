"""The values of the robot model files a scenario names (URDF or SDFormat), checked as it loads.

Drake aborts the whole process on a joint whose lower limit lies above its upper one (a failed
assertion, no exception), and reads a collision mesh whatever its numbers. Before Drake sees
a model, :func:`robot_problem` reads ``domain.robot.model`` and ``collision_spheres`` as XML
(never running anything; at most :data:`MAX_MODEL_BYTES`) and refuses, with the file and line:

* a revolute or prismatic joint's limits that are not numbers, NaN, or lower above upper;
* a collision mesh (OBJ) whose vertices are not finite numbers
  (:func:`~toolbox.manipulation.robot.mesh_check.obj_vertex_problem`);
* a URDF's STL collision mesh that cannot be converted to OBJ (it is converted here, once:
  :func:`~toolbox.manipulation.robot.drake_urdf.stl_collision_problem`);
* a collision mesh of a format Drake does not read for collision (``.dae``, ``.ply``, ...).

Mesh files are found as Drake finds them: ``package://NAME/...`` in ``robot.packages`` or the
shipped ``toolbox_robots``, paths relative to the model file; a file that cannot be found (an
unknown package, a dataset not fetched) is left to Drake, which names it when the domain is
built. Included models (SDFormat ``<include>``) are not followed.
"""

from __future__ import annotations

import importlib.resources
import math
import os
import stat
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

from toolbox.manipulation.robot.drake_urdf import stl_collision_problem
from toolbox.manipulation.robot.mesh_check import obj_vertex_problem

MAX_MODEL_BYTES = 16 * 1024 * 1024
"""Largest model file read here (a URDF is tens of kilobytes)."""
_LIMITED = ("revolute", "prismatic")
DRAKE_MESH_SUFFIXES = (".obj", ".vtk", ".gltf")
"""The collision meshes Drake takes the convex hull of."""


@dataclass
class _Joint:
    name: str
    kind: str
    line: int
    limits: dict[str, tuple[str, int]] = field(default_factory=dict)
    """``lower``/``upper`` -> (the text written, its line)."""


@dataclass
class _Model:
    joints: list[_Joint] = field(default_factory=list)
    meshes: list[tuple[str, int]] = field(default_factory=list)
    """(URI, line) of every collision mesh."""


def robot_problem(robot) -> str | None:
    """Why the model files of a :class:`~toolbox.manipulation.robot.config.RobotConfig` hold
    values Drake cannot use, as ``KEY: FILE:LINE: ...`` (None when they are fine)."""
    packages = _package_folders(robot.packages)
    for key in ("model", "collision_spheres"):
        reference = getattr(robot, key)
        path = None if reference is None else _resolve(reference, packages, None)
        if path is None:
            continue
        problem = model_problem(path, packages)
        if problem is not None:
            return f"{key}: {problem}"
    return None


def model_problem(path: Path, packages: dict[str, Path]) -> str | None:
    """The first unusable joint limit or collision mesh of the model file ``path``."""
    model = _scan(path)
    if isinstance(model, str):
        return model
    for joint in model.joints:
        if joint.kind not in _LIMITED:
            continue
        values = {}
        for end, (text, line) in joint.limits.items():
            try:
                values[end] = float(text)
            except ValueError:
                values[end] = math.nan
            if math.isnan(values[end]):
                return f"{path}:{line}: joint {joint.name!r}: {end} limit {text.strip()!r} is not a number"
        if "lower" in values and "upper" in values and values["lower"] > values["upper"]:
            line = joint.limits["lower"][1]
            return (f"{path}:{line}: joint {joint.name!r}: lower limit {values['lower']:g} is above "
                    f"its upper limit {values['upper']:g}")
    for uri, line in model.meshes:
        mesh = _resolve(uri, packages, path.parent)
        suffix = Path(uri).suffix.lower()
        if mesh is None:
            continue
        if suffix == ".obj":
            problem = obj_vertex_problem(mesh)
            if problem is not None:
                return f"{problem} (a collision mesh of {path}:{line})"
        elif suffix == ".stl" and path.suffix.lower() == ".urdf":
            problem = stl_collision_problem(path, line, uri, packages)
            if problem is not None:
                return problem
        elif suffix not in DRAKE_MESH_SUFFIXES:
            return (f"{path}:{line}: collision mesh {mesh}: Drake reads collision meshes only as "
                    f"{', '.join(DRAKE_MESH_SUFFIXES)} (and the toolbox converts .stl in a URDF); "
                    "convert this file to .obj and name that in the model")
    return None


def _scan(path: Path) -> _Model | str:
    """The joints and collision meshes of a URDF or SDFormat file; a message if unreadable."""
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            return _Model()  # Drake says why when it parses the file
        if info.st_size > MAX_MODEL_BYTES:
            return f"{path}: larger than {MAX_MODEL_BYTES // (1024 * 1024)} MiB; a robot model is at most that"
        data = path.read_bytes()
    except OSError:
        return _Model()
    model, stack, text = _Model(), [], []
    parser = xml.parsers.expat.ParserCreate()

    def start(name: str, attrs: dict) -> None:
        line = parser.CurrentLineNumber
        stack.append(name)
        text.clear()
        if name == "joint" and "name" in attrs and "type" in attrs:
            model.joints.append(_Joint(attrs["name"], attrs["type"], line))
        elif name == "limit" and stack[-2:-1] == ["joint"] and model.joints:  # URDF
            for end in ("lower", "upper"):
                if end in attrs:
                    model.joints[-1].limits[end] = (attrs[end], line)
        elif name == "mesh" and "collision" in stack and "filename" in attrs:  # URDF
            model.meshes.append((attrs["filename"], line))

    def end(name: str) -> None:
        line = parser.CurrentLineNumber
        if name in ("lower", "upper") and stack[-3:-1] == ["axis", "limit"] and model.joints:  # SDFormat
            model.joints[-1].limits[name] = ("".join(text), line)
        elif name == "uri" and stack[-2:-1] == ["mesh"] and "collision" in stack:
            model.meshes.append(("".join(text).strip(), line))
        stack.pop()
        text.clear()

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.CharacterDataHandler = text.append
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError:
        return _Model()  # not XML: Drake's parser names the problem
    return model


def _package_folders(packages: dict[str, str]) -> dict[str, Path]:
    """Package name -> folder: the shipped ``toolbox_robots`` and ``robot.packages`` (a folder,
    or a ``package.xml`` whose folder is the package), those that can be found."""
    folders = {"toolbox_robots": Path(str(importlib.resources.files("toolbox_robots")))}
    for name, reference in packages.items():
        path = _resolve(reference, {}, None)
        if path is not None:
            folders[name] = path.parent if path.is_file() else path
    return folders


def _resolve(reference: str, packages: dict[str, Path], base: Path | None) -> Path | None:
    """The file a model reference or mesh URI names, or None when it cannot be found here."""
    if reference.startswith("dataset://"):
        from toolbox.datasets import DatasetError, dataset_path

        name, _, inside = reference[len("dataset://"):].partition("/")
        try:
            path = dataset_path(name) / inside
        except (DatasetError, KeyError, ValueError):  # not fetched, or no such dataset
            return None
    elif reference.startswith("package://"):
        name, _, inside = reference[len("package://"):].partition("/")
        if name not in packages:
            return None
        path = packages[name] / inside
    elif reference.startswith("file://"):
        path = Path(reference[len("file://"):])
    elif "://" in reference:  # model:// and other schemes: Drake's business
        return None
    else:
        path = Path(reference) if base is None else base / reference
    try:
        return path if path.exists() else None
    except (OSError, ValueError):  # a name too long, a NUL in it
        return None


__all__ = ["MAX_MODEL_BYTES", "model_problem", "robot_problem"]
