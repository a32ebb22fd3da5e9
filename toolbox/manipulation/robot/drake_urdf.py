"""A URDF's text as Drake's parser can take it: STL collision meshes converted to OBJ.

Drake takes the convex hull of every collision mesh and reads only ``.obj``, ``.vtk`` and
``.gltf`` for it. :func:`urdf_for_drake` reads a URDF (as XML, never running anything; at
most :data:`~toolbox.manipulation.robot.model_files.MAX_MODEL_BYTES`), converts each STL file
that a ``<collision>`` names (:func:`~toolbox.manipulation.robot.stl_mesh.obj_for_stl`) and
returns the URDF's text with those ``filename`` attributes naming the OBJ files and every other
plain path made a ``file://`` URL (the text is parsed without a file beside it). Visual meshes
stay as they are. Only STL files inside the folders the scenario names are read: the URDF's
own folder and the robot's packages.

While it rewrites, it also defines a material that a visual names without a colour and that
the URDF never defines (the MotionBenchMaker UR5's ``<material name="black"/>``): Drake refuses
the whole file for it, and the material only colours the picture. It is defined in the colour
Drake draws a visual without material in, and said once per process on the log (INFO).

A mesh problem is :class:`MeshProblem`, one line ``URDF:LINE: collision mesh PATH: what is
wrong``.
"""

from __future__ import annotations

import html
import logging
import os
import re
import xml.parsers.expat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from toolbox.manipulation.robot.model_files import MAX_MODEL_BYTES, resolve
from toolbox.manipulation.robot.stl_mesh import obj_for_stl
from toolbox.safe_files import FileProblem, read_bytes

DEFAULT_RGBA = "0.9 0.9 0.9 1"
"""The colour Drake gives a visual without material."""
_TAG = re.compile(rb"<[^\s/>]+")
_ATTRIBUTE = re.compile(rb"""\s+([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_TAG_END = re.compile(rb"\s*/?>")
_LOG = logging.getLogger(__name__)
_SAID: set[str] = set()


class MeshProblem(ValueError):
    """A collision mesh of a URDF that cannot be used: one located line."""


@dataclass(frozen=True)
class _Reference:
    offset: int
    """Byte offset of the element's start tag."""
    line: int
    value: str
    collision: bool


@dataclass
class _Scan:
    references: list[_Reference] = field(default_factory=list)
    """Every element with a ``filename`` attribute, in the order of the text."""
    robot: int | None = None
    """Byte offset of the ``<robot>`` start tag."""
    coloured: set[str] = field(default_factory=set)
    """Materials given a colour or texture somewhere."""
    bare: dict[str, int] = field(default_factory=dict)
    """Materials named without colour or texture -> the line of the first."""

    def undefined(self) -> dict[str, int]:
        return {name: line for name, line in self.bare.items() if name not in self.coloured}


def urdf_for_drake(urdf: Path, folders: Mapping[str, Path]) -> str | None:
    """The text of the URDF ``urdf`` with its STL collision meshes converted to OBJ (see the
    module docstring); None when it needs no change (parse the file itself). ``folders`` maps
    package names to folders (:func:`~toolbox.manipulation.robot.model_files.package_folders`)."""
    urdf = Path(os.path.abspath(urdf))
    data = read_bytes(urdf, MAX_MODEL_BYTES, "robot model file")
    scan = _scan(data)
    undefined = scan.undefined() if scan.robot is not None else {}
    if not undefined and not any(r.collision and _is_stl(r.value) for r in scan.references):
        return None
    roots = _roots(urdf, folders)
    edits = []  # (start, end, new bytes), in the order of the text
    if undefined:
        at = _tag_end(data, scan.robot)
        edits.append((at, at, b"".join(
            b'<material name="%s"><color rgba="%s"/></material>'
            % (html.escape(name, quote=True).encode("utf-8"), DEFAULT_RGBA.encode())
            for name in undefined)))
        _say_once(urdf, undefined)
    for reference in scan.references:
        if reference.collision and _is_stl(reference.value):
            new = _converted(reference, urdf, folders, roots).as_uri()
        elif "://" not in reference.value:  # Drake takes no plain path in a URDF's text
            new = (urdf.parent / reference.value).as_uri()
        else:
            continue
        edits.append((*_value_span(data, reference.offset), html.escape(new, quote=True).encode()))
    out, done = [], 0
    for start, end, new in sorted(edits, key=lambda edit: edit[0]):
        out += [data[done:start], new]
        done = end
    out.append(data[done:])
    return b"".join(out).decode("utf-8", "replace")


def stl_collision_problem(urdf: Path, line: int, reference: str, folders: Mapping[str, Path]
                          ) -> str | None:
    """Why the STL collision mesh ``reference`` (at ``urdf:line``) cannot be converted (None:
    it can, and now is)."""
    urdf = Path(os.path.abspath(urdf))
    try:
        _converted(_Reference(0, line, reference, True), urdf, folders, _roots(urdf, folders))
    except MeshProblem as problem:
        return str(problem)
    return None


def _roots(urdf: Path, folders: Mapping[str, Path]) -> list[str]:
    return [os.path.realpath(p) for p in (urdf.parent, *folders.values())]


def _converted(reference: _Reference, urdf: Path, folders: Mapping[str, Path], roots) -> Path:
    where = f"{urdf}:{reference.line}: collision mesh"
    path = resolve(reference.value, folders, urdf.parent)
    if path is None:
        raise MeshProblem(f"{where} {reference.value}: cannot be found (an unknown package or "
                          "scheme; name its folder under robot.packages)")
    real = os.path.realpath(path)
    if not any(os.path.commonpath([real, root]) == root for root in roots):
        raise MeshProblem(f"{where} {reference.value}: {real} lies outside the URDF's folder "
                          "and the robot's packages; only files in those are read")
    try:
        return obj_for_stl(path)
    except FileProblem as problem:
        raise MeshProblem(f"{where} {problem}") from None


def _is_stl(value: str) -> bool:
    return value.lower().endswith(".stl")


def _say_once(urdf: Path, undefined: dict[str, int]) -> None:
    if str(urdf) in _SAID:
        return
    _SAID.add(str(urdf))
    names = ", ".join(f"{name!r} (line {line})" for name, line in undefined.items())
    _LOG.info("%s: material %s named without a colour and never defined; defined as rgba %s "
                 "for Drake, which refuses it otherwise", urdf, names, DEFAULT_RGBA)


def _scan(data: bytes) -> _Scan:
    """The elements of a URDF that :func:`urdf_for_drake` may change."""
    scan = _Scan()
    stack: list[str] = []
    materials: list[tuple[str, int, bool]] = []  # open <material>: name, line, coloured
    parser = xml.parsers.expat.ParserCreate()

    def start(name: str, attrs: dict) -> None:
        if name == "robot" and not stack:
            scan.robot = parser.CurrentByteIndex
        if name in ("color", "texture") and stack[-1:] == ["material"] and materials:
            materials[-1] = (*materials[-1][:2], True)
        stack.append(name)
        if name == "material":
            materials.append((attrs.get("name", ""), parser.CurrentLineNumber, False))
        if "filename" in attrs:
            scan.references.append(_Reference(parser.CurrentByteIndex, parser.CurrentLineNumber,
                                              attrs["filename"].strip(), "collision" in stack))

    def end(name: str) -> None:
        stack.pop()
        if name == "material" and materials:
            material, line, coloured = materials.pop()
            if coloured:
                scan.coloured.add(material)
            elif material and "visual" in stack:
                scan.bare.setdefault(material, line)

    parser.StartElementHandler, parser.EndElementHandler = start, end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError:
        return _Scan()  # not XML: Drake's parser names the problem
    return scan


def _attributes(data: bytes, offset: int):
    """The attribute matches of the start tag at ``offset``, then the position after them."""
    position = _TAG.match(data, offset).end()
    while (match := _ATTRIBUTE.match(data, position)) is not None:
        yield match
        position = match.end()
    yield position


def _value_span(data: bytes, offset: int) -> tuple[int, int]:
    """The bytes of the ``filename`` value (inside its quotes) of the start tag at ``offset``."""
    for match in _attributes(data, offset):
        if not isinstance(match, int) and match[1] == b"filename":
            group = 2 if match[2] is not None else 3
            return match.start(group), match.end(group)
    raise ValueError(f"no filename attribute at byte {offset}")  # expat saw one: unreachable


def _tag_end(data: bytes, offset: int) -> int:
    """The position just after the start tag at ``offset``."""
    *_, position = _attributes(data, offset)
    return _TAG_END.match(data, position).end()


__all__ = ["DEFAULT_RGBA", "MeshProblem", "stl_collision_problem", "urdf_for_drake"]
