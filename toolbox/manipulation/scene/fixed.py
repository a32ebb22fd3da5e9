"""Scenario section ``domain.obstacles.fixed``: obstacles written out in the scenario.

Plain pydantic data (Drake only reads a mesh's hull). Each entry is a box, a cylinder, a
sphere or a mesh (its convex hull) chosen by its ``shape`` key, with a ``name``, a ``position_m`` (its centre in the world frame) and an
orientation: ``rpy_rad`` (roll, pitch, yaw about the fixed x, y, z axes, Drake's
``RollPitchYaw``; default zeros) or ``quaternion_wxyz`` (unit norm), not both. The list is
added to every procedurally sampled scene, where each obstacle is called ``fixed_NAME``; the
rejection rules (start clearance, the collision-free pre-grasp IK, a target clear of them)
see it like any other obstacle.

:func:`support_problem` checks that the target region stands on a fixed obstacle when the
procedural table is off (``table.add_box: false``).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from toolbox.manipulation.bounds import MAX_FIXED, MAX_SCENE_M, AsTuple, Rpy, Size, Size3, Vec3
from toolbox.manipulation.scene.shapes import Box, Convex, Cylinder, Obstacle, Sphere
from toolbox.scenario.schema import ExistingFile, StrictModel

PREFIX = "fixed_"
"""A fixed obstacle ``NAME`` is ``fixed_NAME`` in the scene, apart from the generated ones."""
_UNIT_TOLERANCE = 1e-6


Unit = Annotated[float, Field(ge=-1.0, le=1.0)]
Quaternion = Annotated[tuple[Unit, Unit, Unit, Unit], AsTuple]
Scale = Annotated[float, Field(gt=0.0, le=MAX_SCENE_M)]


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll), as Drake's ``RollPitchYaw``."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


class _Placed(StrictModel):
    """Name, position and orientation shared by every shape."""

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", description="Name of the obstacle (letters, digits, _); it is fixed_NAME in the scene.")
    position_m: Vec3 = Field(description="Centre of the obstacle in the world frame (robot base at the origin), in metres; within ±1000 m (MAX_SCENE_M: the arm reaches about 1 m).")
    rpy_rad: Rpy = Field(default=(0.0, 0.0, 0.0), description="Orientation as roll, pitch, yaw about the world x, y, z axes (Drake's RollPitchYaw), in radians (within ±1000); or give quaternion_wxyz.")
    quaternion_wxyz: Quaternion | None = Field(default=None, description="Orientation as a unit quaternion (w, x, y, z); instead of rpy_rad.")

    @model_validator(mode="after")
    def _one_orientation(self) -> _Placed:
        if self.quaternion_wxyz is not None:
            if "rpy_rad" in self.model_fields_set:
                raise ValueError("quaternion_wxyz: give rpy_rad or quaternion_wxyz, not both")
            norm = math.sqrt(sum(v * v for v in self.quaternion_wxyz))
            if abs(norm - 1.0) > _UNIT_TOLERANCE:
                raise ValueError(f"quaternion_wxyz: must have unit norm (within "
                                 f"{_UNIT_TOLERANCE:g}); found norm {norm:.6g}")
        return self

    def quaternion(self) -> tuple[float, float, float, float]:
        return self.quaternion_wxyz or rpy_to_quaternion(*self.rpy_rad)

    @property
    def scene_name(self) -> str:
        return PREFIX + self.name


class FixedBox(_Placed):
    """A box of full extents ``size_m`` along its own x, y, z axes."""

    shape: Literal["box"] = "box"
    size_m: Size3 = Field(description="Full extents (x, y, z) of the box in its own frame, in metres; each > 0 (Drake refuses a box of size 0) and at most 1000 m.")

    def obstacle(self) -> Obstacle:
        roll, pitch, yaw = self.rpy_rad
        if self.quaternion_wxyz is None and roll == 0.0 and pitch == 0.0:  # turned about z only
            return Box(self.scene_name, self.position_m, self.size_m, float(yaw))
        return Box(self.scene_name, self.position_m, self.size_m, quaternion_wxyz=self.quaternion())


class FixedCylinder(_Placed):
    """A cylinder along its own z axis."""

    shape: Literal["cylinder"] = "cylinder"
    radius_m: Size = Field(description="Radius of the cylinder, in metres; positive, at most 1000 m.")
    length_m: Size = Field(description="Length of the cylinder along its own z axis, in metres; positive, at most 1000 m.")

    def obstacle(self) -> Obstacle:
        return Cylinder(self.scene_name, self.position_m, self.radius_m, self.length_m,
                        self.quaternion())


class FixedSphere(_Placed):
    """A sphere (its orientation, if given, changes nothing)."""

    shape: Literal["sphere"] = "sphere"
    radius_m: Size = Field(description="Radius of the sphere, in metres; positive, at most 1000 m.")

    def obstacle(self) -> Obstacle:
        return Sphere(self.scene_name, self.position_m, self.radius_m)


class FixedMesh(_Placed):
    """A mesh (OBJ), as its convex hull: the polytope Drake's collision checker sees and CHOMP
    measures (:class:`~toolbox.manipulation.scene.shapes.Convex`). ``position_m`` and the orientation
    place the mesh's own frame."""

    shape: Literal["mesh"] = "mesh"
    file: ExistingFile = Field(description="The mesh file (OBJ), relative to the scenario file; its vertices must be finite numbers, within 1000 m of its origin once scaled.")
    scale: Annotated[tuple[Scale, Scale, Scale], AsTuple] = Field(default=(1.0, 1.0, 1.0), description="Scale of the mesh along its own x, y, z axes; each positive and at most 1000.")

    @model_validator(mode="after")
    def _has_a_hull(self) -> FixedMesh:
        from toolbox.manipulation.robot.mesh_check import obj_vertex_problem

        if (problem := obj_vertex_problem(self.file, self.scale, MAX_SCENE_M)) is not None:
            raise ValueError(f"file: {problem}")
        self.obstacle()  # the hull is read here, so a bad mesh stops the load at its key
        return self

    def obstacle(self) -> Obstacle:
        from toolbox.manipulation.scene.geometry import convex_from_mesh

        try:
            return convex_from_mesh(self.scene_name, self.file, self.scale, self.position_m,
                                    self.quaternion())
        except ValueError as error:
            raise ValueError(f"file: {error}") from None


FixedObstacle = Annotated[FixedBox | FixedCylinder | FixedSphere | FixedMesh,
                          Field(discriminator="shape")]
FixedObstacles = Annotated[tuple[FixedObstacle, ...], AsTuple, Field(max_length=MAX_FIXED)]
"""At most :data:`~toolbox.manipulation.bounds.MAX_FIXED` obstacles (every scene holds all)."""


def repeated_name(fixed: tuple) -> str | None:
    """The first name given to two fixed obstacles, if any."""
    seen: set[str] = set()
    for spec in fixed:
        if spec.name in seen:
            return spec.name
        seen.add(spec.name)
    return None


def _inside(obstacle: Obstacle, point: tuple[float, float, float]) -> bool:
    local = obstacle.rotation().T @ (
        [p - c for p, c in zip(point, obstacle.center_m)])
    if isinstance(obstacle, Box):
        return all(abs(v) <= s / 2 for v, s in zip(local, obstacle.size_m))
    if isinstance(obstacle, Cylinder):
        return math.hypot(local[0], local[1]) <= obstacle.radius_m and (
            abs(local[2]) <= obstacle.length_m / 2)
    if isinstance(obstacle, Convex):
        planes = obstacle.halfspaces()
        return bool(((planes[:, :3] @ local + planes[:, 3]) <= 0.0).all())
    return math.sqrt(sum(v * v for v in local)) <= obstacle.radius_m


def support_problem(config, depth_m: float = 1e-3) -> str | None:
    """Why the target region of a manipulation ``config`` with ``table.add_box`` false does not
    stand on its fixed obstacles at ``table.top_z_m`` (None when it does, or the table box is
    added): every corner of the region must be inside some fixed obstacle ``depth_m`` below
    that height and inside none ``depth_m`` above it."""
    if config.table.add_box:
        return None
    obstacles = [spec.obstacle() for spec in config.obstacles.fixed]
    top_z_m = config.table.top_z_m
    for x in config.target.x_range_m:
        for y in config.target.y_range_m:
            below, above = (x, y, top_z_m - depth_m), (x, y, top_z_m + depth_m)
            if not any(_inside(o, below) for o in obstacles):
                return (f"with table.add_box false the target stands at top_z_m = {top_z_m:g} m "
                        f"on the fixed obstacles, but no fixed obstacle is under the target "
                        f"region's corner ({x:g}, {y:g}); set table.top_z_m to your table's "
                        "top height or move target.x_range_m / y_range_m onto it")
            if any(_inside(o, above) for o in obstacles):
                return (f"with table.add_box false the target stands at top_z_m = {top_z_m:g} m, "
                        f"but a fixed obstacle reaches above that height at the target "
                        f"region's corner ({x:g}, {y:g}); top_z_m must be the top of the "
                        "surface the target stands on")
    return None


__all__ = ["FixedBox", "FixedCylinder", "FixedObstacle", "FixedObstacles", "FixedSphere",
           "PREFIX", "repeated_name", "rpy_to_quaternion", "support_problem"]
