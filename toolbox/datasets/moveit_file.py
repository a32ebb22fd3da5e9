"""One MoveIt problem file (a planning scene or a motion-plan request): its plain data found by
key path, every value checked as it is taken, every refusal one located line.

The limits a value must keep (a file from a stranger never reaches numpy or Drake with a value
that overflows, warns or costs without bound):

* every number finite; a pose's ``position`` within :data:`MAX_COORDINATE_M` of the frame's
  origin on each axis; a primitive's ``dimensions`` positive and at most :data:`MAX_DIMENSION_M`;
  a joint position at most :data:`MAX_JOINT_VALUE` (radians, or meters for a sliding joint);
* an ``orientation`` quaternion of norm in [:data:`MIN_QUATERNION_NORM`,
  :data:`MAX_QUATERNION_NORM`] (MoveIt normalizes it, and so does the reader; a zero quaternion
  is no rotation, one of norm 1e200 is a corrupt file);
* at most :data:`MAX_PRIMITIVES` primitives in a scene: the collision checker keeps every pair
  of geometries, so 1000 obstacles around the arm take about 0.4 GB and 5 s to load into it and
  2000 about 1.5 GB and 30 s; a larger scene is refused before anything is built.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from toolbox.scenario.model import ScenarioError
from toolbox.scenario.reading import dotted, line, read_yaml, shown

MAX_PRIMITIVES = 2000
"""The most primitives (obstacles) one planning scene may hold."""
MAX_COORDINATE_M = 1e4
"""The largest ``|x|``, ``|y|`` or ``|z|`` of a pose's position (10 km: no arm's scene is wider)."""
MAX_DIMENSION_M = 1e4
"""The largest size, height or radius of a primitive."""
MIN_QUATERNION_NORM = 1e-9
MAX_QUATERNION_NORM = 1e9
MAX_JOINT_VALUE = 1e4
"""The largest ``|position|`` of a joint in a request (about 1600 turns)."""


class ProblemError(ScenarioError):
    """A bad MoveIt problem file: one line per problem, ``FILE:LINE:COL: dotted.key: ...``."""


_REQUIRED = object()
_TYPE_NAMES = {dict: "a mapping", list: "a list", str: "a string", (str, int): "a name or a code",
               (int, float): "a number", (list, dict): "a list or a mapping"}


class ProblemFile:
    """A problem file's plain data and composed nodes, for located errors."""

    def __init__(self, path) -> None:
        self.path = Path(path)
        try:
            self.root, self.data = read_yaml(self.path)
        except ScenarioError as exc:
            raise ProblemError(str(exc).replace("a scenario is a small text file", "a problem file "
                                                "is a small text file").replace("scenario file", "problem file")) from None
        if not isinstance(self.data, dict):
            found = "nothing (an empty file)" if self.root is None else type(self.data).__name__
            raise self.error([], f"the top level must be a mapping; found {found}")

    def error(self, keys: list, message: str) -> ProblemError:
        node, mark = self.root, None
        for key in keys:
            if isinstance(node, yaml.MappingNode):
                node = next((v for k, v in node.value if getattr(k, "value", None) == key), None)
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
                node = node.value[key]
            else:
                node = None
            if node is None:
                break
            mark = node.start_mark
        where = f"{self.path}:{mark.line + 1}:{mark.column + 1}" if mark else f"{self.path}:1:1"
        return ProblemError(line(where, f"{dotted(keys)}: {message}"))

    def value(self, keys: list, kind, default=_REQUIRED):
        """The value at ``keys``: of type ``kind``, or ``default`` if its key is missing."""
        value = self.data
        for depth, key in enumerate(keys):
            if isinstance(value, dict) and key in value:
                value = value[key]
            elif isinstance(value, list) and isinstance(key, int) and key < len(value):
                value = value[key]
            elif isinstance(value, dict) and depth == len(keys) - 1 and default is not _REQUIRED:
                return default
            elif isinstance(value, (dict, list)):
                raise self.error(keys[:depth + 1], "required key is missing")
            else:
                raise self.error(keys[:depth], f"expected a mapping; found {shown(value)}")
        if not isinstance(value, kind) or isinstance(value, bool):
            found = type(value).__name__ if isinstance(value, (dict, list)) else shown(value)
            raise self.error(keys, f"expected {_TYPE_NAMES.get(kind, kind)}; found {found}")
        return value

    def number(self, keys: list, limit: float = math.inf) -> float:
        """The finite number at ``keys``, at most ``limit`` in magnitude."""
        value = self.value(keys, (int, float))
        if not math.isfinite(value):
            raise self.error(keys, f"must be a finite number; found {shown(value)}")
        if abs(value) > limit:
            raise self.error(keys, f"must be within ±{limit:g}; found {shown(value)}")
        return float(value)

    def size(self, keys: list) -> float:
        """The positive size (meters) at ``keys``, at most :data:`MAX_DIMENSION_M`."""
        value = self.number(keys, MAX_DIMENSION_M)
        if value <= 0:
            raise self.error(keys, f"must be positive; found {shown(value)}")
        return value

    def pose(self, keys: list) -> tuple[np.ndarray, np.ndarray]:
        """``position`` and normalized ``orientation`` ([x, y, z, w]) of the pose at ``keys``."""
        parts = []
        for name, axes, limit in (("position", "xyz", MAX_COORDINATE_M), ("orientation", "xyzw", math.inf)):
            raw = self.value(keys + [name], (list, dict))
            if isinstance(raw, dict):
                parts.append([self.number(keys + [name, a], limit) for a in axes])
            elif len(raw) != len(axes):
                raise self.error(keys + [name], f"expected {len(axes)} numbers [{', '.join(axes)}]; found {len(raw)}")
            else:
                parts.append([self.number(keys + [name, i], limit) for i in range(len(axes))])
        norm = math.hypot(*parts[1])  # no overflow on the way: a norm of inf is refused below
        if norm < MIN_QUATERNION_NORM:
            raise self.error(keys + ["orientation"], "a zero quaternion is no rotation ([x, y, z, w]; "
                             "the identity is [0, 0, 0, 1])")
        if norm > MAX_QUATERNION_NORM:
            raise self.error(keys + ["orientation"], f"a quaternion of norm {norm:.3g} (a rotation's is 1; "
                             f"at most {MAX_QUATERNION_NORM:g} is read and normalized)")
        q = np.array(parts[1])
        return np.array(parts[0]), q / np.linalg.norm(q)
