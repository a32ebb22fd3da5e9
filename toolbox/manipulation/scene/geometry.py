"""Obstacles from Drake geometry: a diagram's proximity geometries as the toolbox's shapes, and
scene files (SDFormat, model directives) parsed into a plant with no robot.

Every proximity geometry (of bodies outside the skipped model instances) becomes a
:class:`~toolbox.manipulation.scene.shapes.Box`, :class:`~toolbox.manipulation.scene.shapes.Cylinder`,
:class:`~toolbox.manipulation.scene.shapes.Sphere` or, for a mesh, the
:class:`~toolbox.manipulation.scene.shapes.Convex` of its hull (as Drake's checker sees a mesh) at
its world pose in the given context, named after the geometry (its last ``::`` part, then its
index). A shape the numpy distance cannot measure (a capsule, an ellipsoid, ...) raises
:class:`UnsupportedGeometry` naming the geometry; a new shape kind is one entry of
``_CONVERTERS``.
"""

from __future__ import annotations

import functools
import re

import numpy as np
from pydrake.geometry import Box as BoxShape
from pydrake.geometry import Convex as ConvexShape
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Mesh as MeshShape
from pydrake.geometry import Role
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RotationMatrix
from pydrake.planning import RobotDiagramBuilder

from toolbox.manipulation.robot.mesh_check import obj_vertex_problem
from toolbox.manipulation.scene.shapes import Box, Convex, Cylinder, Obstacle, Sphere

def convex_from_mesh(name: str, file: str, scale=(1.0, 1.0, 1.0), center_m=(0.0, 0.0, 0.0),
                     quaternion_wxyz=(1.0, 0.0, 0.0, 0.0)) -> Convex:
    """The :class:`~toolbox.manipulation.scene.shapes.Convex` obstacle of a mesh file (OBJ; the
    formats Drake computes a convex hull of): the vertices of Drake's own hull of it, so the
    numpy distance and the collision checker measure the same polytope. ``ValueError`` naming
    the file when it is not a regular file of at most 64 MiB or Drake cannot read it."""
    from toolbox.manipulation.robot.model_files import MAX_MESH_BYTES
    from toolbox.safe_files import check_regular_file

    scale = tuple(float(v) for v in (scale if np.ndim(scale) else (scale,) * 3))
    check_regular_file(file, MAX_MESH_BYTES, "mesh file")  # before Drake reads it
    if str(file).lower().endswith(".obj") and (problem := obj_vertex_problem(file)) is not None:
        raise ValueError(problem)  # Drake would take the hull of NaN or infinite vertices
    try:
        hull = MeshShape(str(file), np.array(scale)).GetConvexHull()
    except RuntimeError as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else "cannot read it"
        raise ValueError(f"{file}: no convex hull: {first}") from None
    vertices = tuple(tuple(float(x) for x in hull.vertex(i)) for i in range(hull.num_vertices()))
    return Convex(name, tuple(float(x) for x in center_m), vertices, str(file), scale,
                  tuple(float(x) for x in quaternion_wxyz))


def _mesh_file(name: str, shape) -> str:
    source = shape.source()
    if not source.is_path():
        raise ValueError(f"mesh {name!r} is held in memory; a scene obstacle's mesh must be a file")
    return str(source.path())


_CONVERTERS = {
    BoxShape: lambda name, center, wxyz, s: Box(name, center, (s.width(), s.depth(), s.height()),
                                                quaternion_wxyz=wxyz),
    CylinderShape: lambda name, center, wxyz, s: Cylinder(name, center, s.radius(), s.length(), wxyz),
    SphereShape: lambda name, center, wxyz, s: Sphere(name, center, s.radius()),
    MeshShape: lambda name, center, wxyz, s: convex_from_mesh(name, _mesh_file(name, s), s.scale3(), center, wxyz),
    ConvexShape: lambda name, center, wxyz, s: convex_from_mesh(name, _mesh_file(name, s), s.scale3(), center, wxyz),
}
"""Drake shape type -> (name, centre, quaternion wxyz, shape) -> the toolbox's obstacle."""


class UnsupportedGeometry(ValueError):
    """A proximity geometry whose shape has no obstacle kind (yet)."""

    def __init__(self, geometry: str, shape: str) -> None:
        super().__init__(f"geometry {geometry!r} is a {shape}; obstacles must be boxes, "
                         "cylinders, spheres or meshes (their convex hull)")
        self.geometry, self.shape = geometry, shape


def proximity_obstacles(diagram, context, skip_instances=()) -> tuple[Obstacle, ...]:
    """The proximity geometries of a ``RobotDiagram`` (plant + scene graph) at ``context``,
    except those of bodies in ``skip_instances`` (e.g. the robot), as obstacles."""
    plant, scene_graph = diagram.plant(), diagram.scene_graph()
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    obstacles: list[Obstacle] = []
    for geometry in inspector.GetAllGeometryIds(Role.kProximity):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry))
        if body is not None and body.model_instance() in skip_instances:
            continue
        shape, full_name = inspector.GetShape(geometry), inspector.GetName(geometry)
        convert = _CONVERTERS.get(type(shape))
        if convert is None:
            raise UnsupportedGeometry(full_name, type(shape).__name__)
        X_WG = query.GetPoseInWorld(geometry)
        q = RotationMatrix(X_WG.rotation()).ToQuaternion()
        label = re.sub(r"[^A-Za-z0-9_]+", "_", full_name.split("::")[-1])
        obstacles.append(convert(f"{label}_{len(obstacles)}",
                                 tuple(float(x) for x in X_WG.translation()),
                                 (q.w(), q.x(), q.y(), q.z()), shape))
    return tuple(obstacles)


@functools.cache
def scene_file_obstacles(path: str, packages: tuple[tuple[str, str], ...] = ()) -> tuple[Obstacle, ...]:
    """The obstacles of one SDFormat or model-directive file at the default context.

    ``packages``: (name, folder or package.xml) pairs for its ``package://`` URLs (the
    shipped ``toolbox_robots`` is known too). ``ValueError`` with Drake's first line when the
    file does not parse, or it or a file it names is not a regular file of bounded size
    (:func:`~toolbox.manipulation.robot.model_files.check_model_files`); :class:`UnsupportedGeometry`
    for a shape with no obstacle kind.
    """
    from toolbox.manipulation.robot.model_files import check_model_files, package_folders
    from toolbox.manipulation.robot.packages import add_packages, first_line

    builder = RobotDiagramBuilder(time_step=0.0)
    parser = builder.parser()
    add_packages(parser.package_map(), dict(packages), loc=("scenes", "packages"))
    check_model_files(path, package_folders(dict(packages)), "scene file")  # before Drake reads them
    parser.SetAutoRenaming(True)
    try:
        parser.AddModels(path)
        builder.plant().Finalize()
    except RuntimeError as error:  # Drake's parser reports a bad file as RuntimeError
        raise ValueError(f"{path}: Drake cannot parse it: {first_line(error)}") from None
    diagram = builder.Build()
    try:
        return proximity_obstacles(diagram, diagram.CreateDefaultContext())
    except UnsupportedGeometry:
        raise
    except ValueError as error:  # a mesh it names: say which file named it
        raise ValueError(f"{error} (a mesh of {path})") from None


__all__ = ["UnsupportedGeometry", "convex_from_mesh", "proximity_obstacles", "scene_file_obstacles"]
