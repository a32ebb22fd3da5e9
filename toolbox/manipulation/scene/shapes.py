"""Obstacles as plain data: boxes, cylinders, spheres and convex meshes with any pose (numpy,
no Drake).

Scenes come from the toolbox's own generator (boxes turned about the world z axis), from
MotionBenchMaker (MoveIt boxes and cylinders with quaternion poses) and from explicit lists in
YAML. Every obstacle is a frozen dataclass of tuples: it pickles, hashes, validates itself
(``ValueError`` naming the obstacle and the field), round-trips through ``as_dict`` /
:func:`from_dict`, and :func:`obstacles_to_sdf` writes a scene of them for Drake's parser.
Their signed distance lives in :mod:`toolbox.manipulation.scene.obstacles`.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass
from xml.sax.saxutils import escape

import numpy as np

_IDENTITY_WXYZ = (1.0, 0.0, 0.0, 0.0)
_QUATERNION_TOLERANCE = 1e-6


def _reals(owner: str, name: str, values, count: int) -> tuple:
    """``values`` as a tuple of ``count`` finite reals (their own types kept, for as_dict)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
        raise ValueError(f"{owner}: {name} must be a sequence of {count} numbers. Got {values!r}.")
    out = tuple(values.tolist() if isinstance(values, np.ndarray) else values)
    if len(out) != count or not all(_is_finite(v) for v in out):
        raise ValueError(f"{owner}: {name} must be {count} finite numbers. Got {values!r}.")
    return out


def _is_finite(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _positive(owner: str, name: str, value) -> None:
    if not _is_finite(value) or value <= 0.0:
        raise ValueError(f"{owner}: {name} must be a finite number > 0. Got {value!r}.")


def _positive_xyz(owner: str, name: str, values) -> tuple:
    """``values`` as three finite reals, each > 0 (named ``name[x]`` ... when one is not)."""
    out = _reals(owner, name, values, 3)
    for axis, value in zip("xyz", out):
        _positive(owner, f"{name}[{axis}]", value)
    return out


def _unit_quaternion(owner: str, values) -> tuple[float, float, float, float]:
    q = tuple(float(v) for v in _reals(owner, "quaternion_wxyz", values, 4))
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > _QUATERNION_TOLERANCE:
        raise ValueError(f"{owner}: quaternion_wxyz must have unit norm (within "
                         f"{_QUATERNION_TOLERANCE:g}). Got norm {norm!r}.")
    return tuple(v / norm for v in q)


def quaternion_to_rotation(quaternion_wxyz: Sequence[float]) -> np.ndarray:
    """The rotation matrix R_WL (3×3) of a unit quaternion (w, x, y, z), Drake's convention."""
    w, x, y, z = quaternion_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def yaw_rotation(yaw: np.ndarray) -> np.ndarray:
    """The rotations R_WB (K×3×3) of boxes turned ``yaw`` (K,) about the world z axis."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.zeros((len(yaw), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1] = c, -s
    rot[:, 1, 0], rot[:, 1, 1] = s, c
    rot[:, 2, 2] = 1.0
    return rot


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size_m`` centred at ``center_m``.

    Its orientation is ``yaw_rad`` about the world z axis, or, when ``quaternion_wxyz`` is
    given, that quaternion (then ``yaw_rad`` must be 0).
    """

    name: str
    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    yaw_rad: float = 0.0
    quaternion_wxyz: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        owner = _owner("Box", self.name)
        object.__setattr__(self, "center_m", _reals(owner, "center_m", self.center_m, 3))
        object.__setattr__(self, "size_m", _positive_xyz(owner, "size_m", self.size_m))
        if not _is_finite(self.yaw_rad):
            raise ValueError(f"{owner}: yaw_rad must be a finite number. Got {self.yaw_rad!r}.")
        if self.quaternion_wxyz is not None:
            if self.yaw_rad != 0.0:
                raise ValueError(f"{owner}: give yaw_rad or quaternion_wxyz, not both. "
                                 f"Got yaw_rad={self.yaw_rad!r}.")
            object.__setattr__(self, "quaternion_wxyz",
                               _unit_quaternion(owner, self.quaternion_wxyz))

    @property
    def is_yaw_only(self) -> bool:
        """True when the box turns about z by ``yaw_rad`` (today's scenes): the legacy path."""
        return self.quaternion_wxyz is None

    def rotation(self) -> np.ndarray:
        if self.quaternion_wxyz is None:
            return yaw_rotation(np.array([self.yaw_rad], dtype=float))[0]
        return quaternion_to_rotation(self.quaternion_wxyz)

    def as_dict(self) -> dict:
        out = {"name": self.name, "center_m": list(self.center_m), "size_m": list(self.size_m),
               "yaw_rad": self.yaw_rad}
        if self.quaternion_wxyz is not None:
            out = {"shape": "box", **out, "quaternion_wxyz": list(self.quaternion_wxyz)}
        return out


@dataclass(frozen=True)
class Cylinder:
    """A finite cylinder along its local z axis (Drake, SDFormat, MoveIt), ``length_m`` long."""

    name: str
    center_m: tuple[float, float, float]
    radius_m: float
    length_m: float
    quaternion_wxyz: tuple[float, float, float, float] = _IDENTITY_WXYZ

    def __post_init__(self) -> None:
        owner = _owner("Cylinder", self.name)
        object.__setattr__(self, "center_m", _reals(owner, "center_m", self.center_m, 3))
        _positive(owner, "radius_m", self.radius_m)
        _positive(owner, "length_m", self.length_m)
        object.__setattr__(self, "quaternion_wxyz", _unit_quaternion(owner, self.quaternion_wxyz))

    def rotation(self) -> np.ndarray:
        return quaternion_to_rotation(self.quaternion_wxyz)

    def as_dict(self) -> dict:
        return {"shape": "cylinder", "name": self.name, "center_m": list(self.center_m),
                "radius_m": self.radius_m, "length_m": self.length_m,
                "quaternion_wxyz": list(self.quaternion_wxyz)}


@dataclass(frozen=True)
class Sphere:
    """A sphere of radius ``radius_m`` centred at ``center_m``."""

    name: str
    center_m: tuple[float, float, float]
    radius_m: float

    def __post_init__(self) -> None:
        owner = _owner("Sphere", self.name)
        object.__setattr__(self, "center_m", _reals(owner, "center_m", self.center_m, 3))
        _positive(owner, "radius_m", self.radius_m)

    def rotation(self) -> np.ndarray:
        return np.eye(3)

    def as_dict(self) -> dict:
        return {"shape": "sphere", "name": self.name, "center_m": list(self.center_m),
                "radius_m": self.radius_m}


@dataclass(frozen=True)
class Convex:
    """A convex polytope: the convex hull of a mesh file (OBJ), as Drake's collision checker
    sees a mesh. ``vertices_m`` are the hull's vertices in the mesh's own frame (``scale``
    applied), which is posed at ``center_m`` / ``quaternion_wxyz``; ``file`` and ``scale``
    are what the SDFormat scene names, so the checker's hull and this one are the same
    points' hull. Build one from a mesh with
    :func:`toolbox.manipulation.scene.geometry.convex_from_mesh`."""

    name: str
    center_m: tuple[float, float, float]
    vertices_m: tuple[tuple[float, float, float], ...]
    file: str
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    quaternion_wxyz: tuple[float, float, float, float] = _IDENTITY_WXYZ

    def __post_init__(self) -> None:
        owner = _owner("Convex", self.name)
        object.__setattr__(self, "center_m", _reals(owner, "center_m", self.center_m, 3))
        object.__setattr__(self, "scale", _positive_xyz(owner, "scale", self.scale))
        if isinstance(self.vertices_m, (str, bytes)) or not isinstance(
                self.vertices_m, (Sequence, np.ndarray)) or len(self.vertices_m) < 4:
            raise ValueError(f"{owner}: vertices_m must hold at least 4 points. Got "
                             f"{self.vertices_m!r:.80}.")
        vertices = tuple(_reals(owner, f"vertices_m[{i}]", v, 3) for i, v in enumerate(self.vertices_m))
        object.__setattr__(self, "vertices_m", vertices)
        points = np.array(vertices, dtype=float)
        if np.linalg.matrix_rank(points[1:] - points[0], tol=1e-9) < 3:
            raise ValueError(f"{owner}: vertices_m span no volume (a flat or degenerate hull).")
        if not isinstance(self.file, str) or not self.file:
            raise ValueError(f"{owner}: file must name the mesh file. Got {self.file!r}.")
        object.__setattr__(self, "quaternion_wxyz", _unit_quaternion(owner, self.quaternion_wxyz))

    def rotation(self) -> np.ndarray:
        return quaternion_to_rotation(self.quaternion_wxyz)

    def halfspaces(self) -> np.ndarray:
        """The hull's faces as rows ``(n_x, n_y, n_z, b)`` in the mesh frame, ``n`` a unit
        outward normal: a point ``p`` is inside where every ``n·p + b <= 0``."""
        from scipy.spatial import ConvexHull

        return ConvexHull(np.array(self.vertices_m, dtype=float)).equations

    def as_dict(self) -> dict:
        return {"shape": "convex", "name": self.name, "center_m": list(self.center_m),
                "vertices_m": [list(v) for v in self.vertices_m], "file": self.file,
                "scale": list(self.scale), "quaternion_wxyz": list(self.quaternion_wxyz)}


Obstacle = Box | Cylinder | Sphere | Convex
SHAPES: dict[str, type] = {"box": Box, "cylinder": Cylinder, "sphere": Sphere, "convex": Convex}


def _owner(kind: str, name) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"{kind}: name must be a non-empty string. Got {name!r}.")
    return f"{kind} {name!r}"


def from_dict(data: Mapping) -> Obstacle:
    """The obstacle of an ``as_dict()`` mapping; ``shape`` ("box", "cylinder", "sphere", "convex")
    defaults to "box", so today's box dicts load unchanged."""
    data = dict(data)
    shape = data.pop("shape", "box")
    if not isinstance(shape, str) or shape not in SHAPES:
        raise ValueError(f"Obstacle {data.get('name')!r}: unknown shape {shape!r}; "
                         f"expected one of {sorted(SHAPES)}.")
    cls = SHAPES[shape]
    fields = list(cls.__dataclass_fields__)
    for key in data:
        if key not in fields:
            close = difflib.get_close_matches(str(key), fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"{cls.__name__} {data.get('name')!r}: unknown field {key!r}{hint}.")
    required = [n for n, f in cls.__dataclass_fields__.items()
                if f.default is MISSING and f.default_factory is MISSING]
    missing = [n for n in required if n not in data]
    if missing:
        raise ValueError(f"{cls.__name__} {data.get('name')!r}: missing field(s) {missing}.")
    return cls(**data)


def _colour(name: str) -> str:
    return "0.2 0.7 0.2 1" if name == "target" else (
        "0.55 0.4 0.25 1" if name == "table" else "0.45 0.5 0.7 1")


def _sdf_pose_and_geometry(obstacle: Obstacle) -> tuple[str, str]:
    x, y, z = obstacle.center_m
    if isinstance(obstacle, Box) and obstacle.is_yaw_only:  # boxes_to_sdf's text, byte for byte
        sx, sy, sz = obstacle.size_m
        return (f"<pose>{x:.6f} {y:.6f} {z:.6f} 0 0 {obstacle.yaw_rad:.6f}</pose>",
                f"<geometry><box><size>{sx:.6f} {sy:.6f} {sz:.6f}</size></box></geometry>")
    w, qx, qy, qz = getattr(obstacle, "quaternion_wxyz", _IDENTITY_WXYZ)
    numbers_ = " ".join(repr(float(v)) for v in (x, y, z, qx, qy, qz, w))
    pose = f'<pose rotation_format="quat_xyzw">{numbers_}</pose>'
    if isinstance(obstacle, Box):
        size = " ".join(repr(float(v)) for v in obstacle.size_m)
        return pose, f"<geometry><box><size>{size}</size></box></geometry>"
    if isinstance(obstacle, Cylinder):
        return pose, (f"<geometry><cylinder><radius>{float(obstacle.radius_m)!r}</radius>"
                      f"<length>{float(obstacle.length_m)!r}</length></cylinder></geometry>")
    if isinstance(obstacle, Convex):
        scale = " ".join(repr(float(v)) for v in obstacle.scale)
        uri = obstacle.file if "://" in obstacle.file else f"file://{os.path.abspath(obstacle.file)}"
        return pose, (f"<geometry><mesh><uri>{escape(uri)}</uri><scale>{scale}</scale>"
                      "<drake:declare_convex/></mesh></geometry>")
    return pose, f"<geometry><sphere><radius>{float(obstacle.radius_m)!r}</radius></sphere></geometry>"


def obstacles_to_sdf(obstacles: Sequence[Obstacle], model_name: str = "scene", note: str = "",
                     visuals: bool = True) -> str:
    """A static SDFormat 1.9 model with one collision + visual per obstacle (no visuals when
    ``visuals`` is false: the collision checker's model needs none).

    Yaw-only boxes are written as ``robot.boxes_to_sdf`` writes them (6 decimals, the same
    text byte for byte); other obstacles carry a ``quat_xyzw`` pose at full precision.
    """
    if "--" in note:
        raise ValueError(f"The note of an SDFormat scene cannot contain '--'. Got {note!r}.")
    repeated = sorted(n for n, count in Counter(o.name for o in obstacles).items() if count > 1)
    if repeated:
        raise ValueError(f"Obstacle names must be unique in an SDFormat link. Got {repeated}.")
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- {note} -->" if note else "<!-- toolbox manipulation scene -->",
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">' if any(
            isinstance(o, Convex) for o in obstacles) else '<sdf version="1.9">',
        f'  <model name="{escape(model_name, {chr(34): "&quot;"})}">',
        "    <static>true</static>",
        '    <link name="obstacles">',
    ]
    for obstacle in obstacles:
        pose, geometry = _sdf_pose_and_geometry(obstacle)
        name = escape(obstacle.name, {'"': "&quot;"})
        lines.append(f'      <collision name="{name}">{pose}{geometry}</collision>')
        if visuals:
            lines.append(
                f'      <visual name="{name}">{pose}{geometry}'
                f"<material><diffuse>{_colour(obstacle.name)}</diffuse></material></visual>"
            )
    lines += ["    </link>", "  </model>", "</sdf>", ""]
    return "\n".join(lines)


__all__ = [
    "SHAPES",
    "Box",
    "Convex",
    "Cylinder",
    "Obstacle",
    "Sphere",
    "from_dict",
    "obstacles_to_sdf",
    "quaternion_to_rotation",
    "yaw_rotation",
]
