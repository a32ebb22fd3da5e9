"""The arm as a recording draws it: light enough for a page that opens in seconds, in colour.

Meshcat embeds every mesh file it draws in the page as text. The MotionBenchMaker Panda's visual
meshes are 9 MB of OBJ text (12 000 to 22 000 triangles a link), and their materials name a
texture (``colors.png``) the dataset lacks, so meshcat draws them black. A recording therefore
draws a body whose visual meshes exceed :data:`MAX_VISUAL_MESH_BYTES` from its collision
geometry instead (the geometry success is judged on; a few hundred triangles a link), in
the model's colour for the body (:data:`ARM` if it gives none), each mesh copied without
normals, texture coordinates or materials and with its coordinates rounded to 0.1 mm
(:func:`compact_obj`); a collision mesh whose copy would still be larger than
:data:`MAX_VISUAL_MESH_BYTES` is drawn as its convex hull, which is what Drake's collision
queries (and so the certificate) use for it (:func:`hull_obj`). Other visual meshes are kept; one that names no materials, or a missing
texture, is drawn from such a copy too, in the model's colour for it. Primitives (the shipped
arm's capsules) are left as they are.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from pydrake.geometry import GeometryInstance, IllustrationProperties, Mesh, Rgba, Role

from toolbox.manipulation.robot.model_files import MAX_MESH_BYTES
from toolbox.safe_files import FileProblem, check_regular_file, read_bytes

ARM = (0.86, 0.87, 0.9, 1.0)
"""Colour of a body drawn from its collision geometry when the model gives it none."""
MAX_VISUAL_MESH_BYTES = 256 << 10
"""A body whose visual mesh files are larger than this in all is drawn from its collision geometry."""
DIGITS = 4
"""Decimals kept of a compact mesh's coordinates (0.1 mm in metres)."""


def simplify_arm(plant, scene_graph, arm, folder: Path) -> None:
    """Before a ``MeshcatVisualizer`` is added: each body of ``arm`` whose visual meshes are
    too large is drawn from its collision geometry; each kept mesh that names a missing
    texture from a copy without materials (see the module docstring). Copies go to ``folder``."""
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    for body_index in plant.GetBodyIndices(arm):
        body = plant.get_body(body_index)
        visuals = list(plant.GetVisualGeometriesForBody(body))
        collisions = list(plant.GetCollisionGeometriesForBody(body))
        if collisions and _mesh_bytes(inspector, visuals) > MAX_VISUAL_MESH_BYTES:
            colour = _colour(inspector, visuals[0], Rgba(*ARM))
            for geometry in collisions:
                _redraw(scene_graph, source, geometry, folder, colour, "_drawn")
            for geometry in visuals:
                scene_graph.RemoveRole(source, geometry, Role.kIllustration)
            continue
        for geometry in visuals:
            shape = inspector.GetShape(geometry)
            if isinstance(shape, Mesh) and shape.source().is_path() and _without_materials(
                    Path(shape.source().path())):
                colour = _colour(inspector, geometry, Rgba(0.9, 0.9, 0.9, 1.0))
                _redraw(scene_graph, source, geometry, folder, colour, "_plain")
                scene_graph.RemoveRole(source, geometry, Role.kIllustration)


def _colour(inspector, geometry, default: Rgba) -> Rgba:
    """The model's diffuse colour of a visual geometry (``default`` if it gives none)."""
    properties = inspector.GetIllustrationProperties(geometry)
    return default if properties is None else properties.GetPropertyOrDefault("phong", "diffuse", default)


def _without_materials(obj: Path) -> bool:
    """Whether meshcat would draw an OBJ file without materials of its own (it names no
    material file that is there), or black (it names a texture that is not there): a compact
    copy in the model's colour then draws it as meant."""
    try:
        lines = _text(obj).splitlines()
    except FileProblem:
        return False
    libraries = [obj.parent / line.split(None, 1)[1].strip() for line in lines
                 if line.startswith("mtllib ") and len(line.split()) > 1]
    return not any(path.is_file() for path in libraries) or names_missing_texture(obj)


def _mesh_bytes(inspector, geometries) -> int:
    """The total size of the mesh files the geometries name (0 for primitives)."""
    total = 0
    for geometry in geometries:
        shape = inspector.GetShape(geometry)
        if isinstance(shape, Mesh) and shape.source().is_path():
            try:
                total += Path(shape.source().path()).stat().st_size
            except OSError:
                continue
    return total


def _redraw(scene_graph, source, geometry, folder: Path, colour: Rgba, suffix: str) -> None:
    """A new illustration geometry on the frame of ``geometry``: its shape (a mesh as a
    :func:`compact_obj` copy in ``folder``) in ``colour``."""
    inspector = scene_graph.model_inspector()
    shape = inspector.GetShape(geometry)
    if isinstance(shape, Mesh) and shape.source().is_path():
        path = Path(shape.source().path())
        copy = folder / f"{geometry.get_value()}_{path.stem}.obj"
        text = compact_obj(path)
        if suffix == "_drawn" and len(text) > MAX_VISUAL_MESH_BYTES:
            text = hull_obj(text)
        copy.write_text(text, encoding="utf-8")
        shape = Mesh(str(copy), shape.scale3())
    drawn = scene_graph.RegisterGeometry(source, inspector.GetFrameId(geometry), GeometryInstance(
        inspector.GetPoseInFrame(geometry), shape, f"{inspector.GetName(geometry)}{suffix}"))
    properties = IllustrationProperties()
    properties.AddProperty("phong", "diffuse", colour)
    scene_graph.AssignRole(source, drawn, properties)


def compact_obj(path: Path) -> str:
    """An OBJ file's vertices (rounded to :data:`DIGITS` decimals) and faces (vertex indices
    only, polygons as triangle fans), without normals, texture coordinates or materials."""
    stat = path.stat()
    return _compact(str(path), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _compact(path: str, size: int, mtime_ns: int) -> str:
    """:func:`compact_obj` of one version of a file (``size``, ``mtime_ns``: the cache's key)."""
    vertices: list[str] = []
    faces: list[str] = []
    for line in _text(Path(path)).splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "v" and len(words) >= 4:
            vertices.append("v " + " ".join(_number(w) for w in words[1:4]))
        elif words[0] == "f" and len(words) >= 4:
            n = len(vertices)
            ids = [int(w.split("/")[0]) for w in words[1:]]
            ids = [i if i > 0 else n + 1 + i for i in ids]  # negative: counted back from here
            faces.extend(f"f {ids[0]} {ids[k]} {ids[k + 1]}" for k in range(1, len(ids) - 1))
    return "\n".join([*vertices, *faces, ""])


def hull_obj(obj_text: str) -> str:
    """The convex hull of a :func:`compact_obj` text's vertices, as OBJ text of the same kind
    (outward-facing triangles)."""
    from scipy.spatial import ConvexHull

    points = np.array([[float(w) for w in line.split()[1:4]] for line in obj_text.splitlines()
                       if line.startswith("v ")])
    hull = ConvexHull(points)
    centre = points[hull.vertices].mean(axis=0)
    used = {int(v): i + 1 for i, v in enumerate(hull.vertices)}
    lines = ["v " + " ".join(_number(repr(float(c))) for c in points[v]) for v in hull.vertices]
    for a, b, c in hull.simplices:
        if np.dot(np.cross(points[b] - points[a], points[c] - points[a]), points[a] - centre) < 0:
            b, c = c, b  # outward normal
        lines.append(f"f {used[int(a)]} {used[int(b)]} {used[int(c)]}")
    return "\n".join([*lines, ""])


def _number(word: str) -> str:
    text = f"{float(word):.{DIGITS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def names_missing_texture(obj: Path) -> bool:
    """Whether an OBJ file's material library, or a texture it names, is not there or is not a
    regular file of at most ``MAX_MESH_BYTES`` (Meshcat would read it as it is)."""
    try:
        lines = _text(obj).splitlines()
    except FileProblem:
        return False  # the model's build checked its meshes; this one changed since
    for line in lines:
        if line.startswith("mtllib "):
            mtl = obj.parent / line.split(None, 1)[1].strip()
            try:
                entries = _text(mtl, "material file").splitlines()
            except FileProblem as problem:
                if problem.missing:
                    continue  # no materials at all: meshcat draws the geometry's own colour
                return True
            for entry in entries:
                words = entry.split()
                if words and words[0].startswith("map_"):
                    try:
                        check_regular_file(mtl.parent / words[-1], MAX_MESH_BYTES, "texture")
                    except FileProblem:
                        return True
    return False


def _text(path: Path, what: str = "mesh file") -> str:
    """A mesh's or material's text, as ``read_text(errors="replace")`` reads it, within bounds."""
    text = read_bytes(path, MAX_MESH_BYTES, what).decode("utf-8", "replace")
    return text.replace("\r\n", "\n").replace("\r", "\n")
