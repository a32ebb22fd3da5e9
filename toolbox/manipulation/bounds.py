"""The bounds of the manipulation domain's scenario values, and the bounded types that carry them.

A scenario's numbers are refused as it loads when no run could use them: a size that is not
positive (Drake aborts on a box of zero or negative size), a coordinate or length beyond
:data:`MAX_SCENE_M` (1e300 overflows the distance arithmetic), a joint value beyond
:data:`MAX_JOINT`, and counts beyond what a 24 GB, 2-core machine can evaluate (each
constant says why). Every type here is plain pydantic data; YAML lists become tuples.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BeforeValidator, Field

MAX_SCENE_M = 1000.0
"""Largest coordinate, length or size in the arm's scene, in metres: the arm reaches about
1 m, so the cap only refuses absurd values (1e300 overflows the distance arithmetic)."""
MAX_JOINT = 1000.0
"""Largest joint position or limit (rad, or m for a prismatic joint); revolute joints turn
within a few multiples of pi."""
MAX_ANGLE_RAD = 1000.0
"""Largest orientation angle, in radians (every orientation is reached within pi)."""
MAX_JOINTS = 64
"""Most planned joints of an arm (serial arms have 6 or 7)."""
MAX_TIME_S = 3600.0
"""Largest wall-clock safety net of one solve, in seconds (an hour: the iteration budgets
bind long before)."""
MAX_QUERIES = 10_000_000
"""Most collision or distance queries one budget may allow (about 0.1 ms each: 1000 s)."""
MAX_BOXES = 100
"""Most clutter boxes of one kind a scene draws (each costs CHOMP one distance per sphere and
iteration)."""
MAX_FIXED = 1000
"""Most fixed obstacles written in a scenario (every scene holds all of them)."""
MAX_SEEDS = 1000
"""Most seeds of one kind (left, right, direct) in the library: every seed is optimized on
every environment."""
MAX_WAYPOINTS = 1000
"""Most waypoints of a seed (32 by default): CHOMP's work and the stored trajectory grow with
them."""
MAX_ITERATIONS = 10_000
"""Most iterations of one local optimization (CHOMP runs 20 by default, ~1 ms each)."""
MAX_OPTIMIZER_WORK = 5_000_000
"""Most waypoint-iterations of one CHOMP run, ``max_iterations x n_waypoints x (1 +
edge_samples)``: about 60 us each on one core, so at most five minutes per seed."""
MAX_NAMES = 10_000
"""Most entries of a list of names or pairs (joints, collision pairs, families, files)."""


def _list_to_tuple(value: object) -> object:
    """YAML gives lists; the fields are tuples (hashable, frozen). Elements stay strict."""
    return tuple(value) if isinstance(value, list) else value


AsTuple = BeforeValidator(_list_to_tuple)
Coordinate = Annotated[float, Field(ge=-MAX_SCENE_M, le=MAX_SCENE_M)]
"""A coordinate or signed offset in the scene, in metres."""
Length = Annotated[float, Field(ge=0.0, le=MAX_SCENE_M)]
"""A distance or length that may be 0, in metres."""
Size = Annotated[float, Field(gt=0.0, le=MAX_SCENE_M)]
"""A box, cylinder or sphere dimension, in metres: positive (Drake refuses 0)."""
JointValue = Annotated[float, Field(ge=-MAX_JOINT, le=MAX_JOINT)]
Angle = Annotated[float, Field(ge=-MAX_ANGLE_RAD, le=MAX_ANGLE_RAD)]
BoxCount = Annotated[int, Field(ge=0, le=MAX_BOXES)]

Vec2 = Annotated[tuple[Coordinate, Coordinate], AsTuple]
Vec3 = Annotated[tuple[Coordinate, Coordinate, Coordinate], AsTuple]
Size3 = Annotated[tuple[Size, Size, Size], AsTuple]
Rpy = Annotated[tuple[Angle, Angle, Angle], AsTuple]
CoordinateRange = Annotated[tuple[Coordinate, Coordinate], AsTuple]
LengthRange = Annotated[tuple[Length, Length], AsTuple]
SizeRange = Annotated[tuple[Size, Size], AsTuple]
AngleRange = Annotated[tuple[Angle, Angle], AsTuple]
CountRange = Annotated[tuple[BoxCount, BoxCount], AsTuple]
Joints = Annotated[tuple[JointValue, ...], AsTuple, Field(max_length=MAX_JOINTS)]
"""Positions of the planned joints (rad or m), at most :data:`MAX_JOINTS` of them."""
Names = Annotated[tuple[str, ...], AsTuple, Field(max_length=MAX_NAMES)]


__all__ = ["MAX_ANGLE_RAD", "MAX_BOXES", "MAX_FIXED", "MAX_ITERATIONS", "MAX_JOINT", "MAX_JOINTS",
           "MAX_NAMES", "MAX_OPTIMIZER_WORK", "MAX_QUERIES", "MAX_SCENE_M", "MAX_SEEDS",
           "MAX_TIME_S", "MAX_WAYPOINTS", "Angle", "AngleRange", "AsTuple", "BoxCount",
           "Coordinate", "CoordinateRange", "CountRange", "JointValue", "Joints", "Length",
           "LengthRange", "Names", "Rpy", "Size", "Size3", "SizeRange", "Vec2", "Vec3"]
