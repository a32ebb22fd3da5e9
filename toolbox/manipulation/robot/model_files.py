"""The files a robot or scene model names, checked before Drake reads any of them (no Drake here).

Drake reads a URDF, SDFormat or model-directive file whole and then every file it names (meshes,
included models); a FIFO, ``/dev/zero`` or a 20 GB sparse file among them is a hang or a
``std::bad_alloc`` inside Drake. :func:`check_model_files` reads the model file (at most
:data:`MAX_MODEL_BYTES`), finds every file it names (``filename="..."`` attributes, ``<uri>``
elements, ``file:`` entries of model directives; entities and CDATA decoded, so the scan finds
at least what Drake's parser sees) and checks each: a model file again (recursively, at most
:data:`MAX_NAMED_FILES` in all), anything else a regular file of at most
:data:`MAX_MESH_BYTES`. A named file that does not exist, a folder, or a URL this module cannot
resolve (an unknown package, ``http://``) is left to Drake, whose own error is then reported.

:func:`package_folders` maps package names to folders as the toolbox's ``PackageMap`` will
(``toolbox_robots``, then the scenario's ``packages``: a folder, or a ``package.xml`` whose
``<name>`` names the folder it lies in).
"""

from __future__ import annotations

import html
import importlib.resources
import os
import re
from collections.abc import Mapping
from pathlib import Path

from toolbox.safe_files import FileProblem, check_regular_file, read_bytes

MAX_MODEL_BYTES = 16 << 20
"""Largest URDF, SDFormat or model-directive file (the Panda's spherized URDF is 18 KB)."""
MAX_MESH_BYTES = 64 << 20
"""Largest mesh or other file a model names (the largest shipped mesh is 2.2 MB)."""
MAX_PACKAGE_XML_BYTES = 1 << 20
"""Largest ``package.xml``."""
MAX_NAMED_FILES = 5000
"""Most files checked for one model: itself and every file it names, recursively."""
MODEL_SUFFIXES = (".urdf", ".sdf", ".xml", ".dmd.yaml", ".yaml")
"""Files read as models (scanned for the files they name); any other named file is a mesh."""

_URI = re.compile(rb"<uri\s*>(.*?)</uri\s*>", re.S)
_FILENAME = re.compile(rb"""\bfilename\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_DIRECTIVE_FILE = re.compile(rb"""\bfile\s*:\s*["']?([^"'\s,}\]#]+)""")
_CDATA = re.compile(r"<!\[CDATA\[(.*?)\]\]>", re.S)
_PACKAGE_NAME = re.compile(rb"<name\s*>\s*([^<]*?)\s*</name\s*>")


def toolbox_robots() -> Path:
    """The folder of the shipped package ``toolbox_robots``."""
    return Path(str(importlib.resources.files("toolbox_robots")))


def package_folders(packages: Mapping[str, str]) -> dict[str, Path]:
    """``NAME -> folder`` of ``toolbox_robots`` and ``packages`` (NAME -> a folder or its
    ``package.xml``, a path or a ``dataset://`` URL); a dataset not fetched yet is left out."""
    folders = {"toolbox_robots": toolbox_robots()}
    for name, reference in packages.items():
        path = _local(reference)
        if path is None or not path.exists():
            continue
        if path.is_dir():
            folders.setdefault(name, path)
        else:  # Drake names the package by the file's <name>, not by NAME
            match = _PACKAGE_NAME.search(read_bytes(path, MAX_PACKAGE_XML_BYTES, "package.xml"))
            if match:
                folders.setdefault(html.unescape(match[1].decode("utf-8", "replace")), path.parent)
    return folders


def _local(reference: str) -> Path | None:
    """The path of a plain or ``dataset://`` reference (None for a dataset not fetched)."""
    if not reference.startswith("dataset://"):
        return Path(reference)
    from toolbox.datasets import DatasetNotFound, dataset_path

    name, _, inside = reference[len("dataset://"):].partition("/")
    try:
        return Path(dataset_path(name)) / inside
    except DatasetNotFound:
        return None


def resolve(reference: str, folders: Mapping[str, Path], here: Path | None = None) -> Path | None:
    """The path ``reference`` names (``package://``/``model://`` through ``folders``,
    ``file://``, ``dataset://``, a path relative to ``here``); None if it cannot be known."""
    for scheme in ("package://", "model://"):
        if reference.startswith(scheme):
            name, _, inside = reference[len(scheme):].partition("/")
            return folders[name] / inside if name in folders else None
    if reference.startswith("file://"):
        return Path(reference[len("file://"):])
    if reference.startswith("dataset://"):
        return _local(reference)
    if "://" in reference:
        return None
    path = Path(reference)
    return path if path.is_absolute() or here is None else here / path


def named_files(data: bytes, suffix: str) -> list[str]:
    """Every file reference in a model file's text, as Drake's parser will see it."""
    if suffix.endswith((".yaml", ".yml")):
        found = [m[1] for m in _DIRECTIVE_FILE.finditer(data)]
    else:
        found = [m[1] or m[2] for m in _FILENAME.finditer(data)] + [m[1] for m in _URI.finditer(data)]
    out = []
    for raw in found:
        text = _CDATA.sub(lambda m: m[1], raw.decode("utf-8", "replace"))
        text = html.unescape(text).strip()
        if text:
            out.append(text)
    return out


def check_model_files(path, folders: Mapping[str, Path], what: str = "robot model file") -> int:
    """Check a model file and every file it names, recursively (see the module docstring);
    the number of files checked. :class:`~toolbox.safe_files.FileProblem` names the first bad
    file and, for a named one, the file that names it."""
    path = Path(path)
    seen: set[str] = set()
    pending: list[tuple[Path, Path | None]] = [(path, None)]
    while pending:
        file, named_by = pending.pop()
        key = os.path.realpath(file)
        if key in seen:
            continue
        seen.add(key)
        if len(seen) > MAX_NAMED_FILES:
            raise FileProblem(path, f"{what} names more than {MAX_NAMED_FILES} files (counting "
                                    "the files they name)")
        model = named_by is None or file.name.lower().endswith(MODEL_SUFFIXES)
        try:
            if not model:
                check_regular_file(file, MAX_MESH_BYTES, "mesh file")
                continue
            data = read_bytes(file, MAX_MODEL_BYTES, what if named_by is None else "model file")
        except FileProblem as problem:
            if named_by is None:
                raise
            if problem.missing or problem.kind == "a directory":
                continue  # Drake says what it makes of it
            raise FileProblem(file, f"{problem.message} (named in {named_by})") from None
        for reference in named_files(data, file.name.lower()):
            target = resolve(reference, folders, file.parent)
            if target is not None:
                pending.append((target, file))
    return len(seen)


def check_robot_files(robot, keys=("model", "srdf", "collision_spheres")) -> tuple[str, str] | None:
    """The first problem ``(key, message)`` of a :class:`RobotConfig`'s files (None if none):
    its model files as :func:`check_model_files` checks them, its SRDF a regular file of at
    most ``MAX_SRDF_BYTES``. A reference that cannot be resolved yet (a dataset not
    fetched, an unknown package) is left to the model's build, which says what is missing."""
    from toolbox.manipulation.robot.srdf import MAX_SRDF_BYTES

    folders = None
    for key in keys:
        reference = getattr(robot, key)
        if reference is None:
            continue
        try:
            folders = package_folders(robot.packages) if folders is None else folders
            path = resolve(reference, folders)
            if path is None:
                continue
            if key == "srdf":
                check_regular_file(path, MAX_SRDF_BYTES, "SRDF file")
            else:
                check_model_files(path, folders)
        except FileProblem as problem:
            if problem.missing and problem.path == path:
                continue  # the build names the reference (and the fetch command for a dataset)
            return ("packages" if folders is None else key), str(problem)
    return None


__all__ = ["check_robot_files", "MAX_MESH_BYTES", "MAX_MODEL_BYTES", "MAX_NAMED_FILES", "MAX_PACKAGE_XML_BYTES",
           "check_model_files", "named_files", "package_folders", "resolve", "toolbox_robots"]
