"""The values of mesh files a scenario names, checked before Drake reads them.

Drake takes the convex hull of an OBJ file whatever its numbers: a vertex of NaN or infinity
comes back as a hull that is silently wrong, and a vertex of 1e300 overflows every distance.
:func:`obj_vertex_problem` reads only the ``v`` lines of an OBJ file (the vertices; normals,
texture coordinates and faces are Drake's business) and says what is wrong with the first bad
one, as ``PATH:LINE: ...``. Reading is bounded: at most :data:`MAX_MESH_BYTES` bytes and
:data:`MAX_LINE_BYTES` per line; an answer is cached per file, size and modification time.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import stat
from pathlib import Path

MAX_MESH_BYTES = 256 * 1024 * 1024
"""Largest mesh file read here (a robot link's mesh is a few MB)."""
MAX_LINE_BYTES = 4096
"""Longest line of an OBJ file read here."""
MAX_VERTEX = 1e6
"""Largest absolute vertex coordinate in a file's own units (1000 km in metres, 1 km in
millimetres): beyond, the hull's arithmetic loses every digit that matters at the arm."""


def obj_vertex_problem(path: str | Path, scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
                       limit_m: float | None = None) -> str | None:
    """Why the vertices of the OBJ file ``path`` are unusable (None when they are fine):
    ``PATH:LINE: vertex N: ...`` for the first vertex that is not three numbers, not finite,
    beyond :data:`MAX_VERTEX`, or (with ``limit_m``) beyond ``limit_m`` once multiplied by
    ``scale``. A file that cannot be read is left to the reader that needs it."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(info.st_mode):  # a FIFO would block; the reader that needs it says why
        return None
    return _problem(str(path), info.st_size, info.st_mtime_ns, tuple(float(s) for s in scale), limit_m)


@functools.lru_cache(maxsize=256)
def _problem(path: str, size: int, mtime_ns: int, scale: tuple[float, float, float],
             limit_m: float | None) -> str | None:
    if size > MAX_MESH_BYTES:
        return f"{path}: larger than {MAX_MESH_BYTES // (1024 * 1024)} MiB; a mesh is at most that"
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as file:
            if not stat.S_ISREG(os.fstat(file.fileno()).st_mode):
                return None
            return _vertex_problem(path, file, scale, limit_m)
    except OSError:
        return None


def _vertex_problem(path: str, file, scale, limit_m) -> str | None:
    vertex = 0
    for number in itertools.count(1):  # the file's size bounds the lines
        raw = file.readline(MAX_LINE_BYTES + 1)
        if not raw:
            return None
        if len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
            return f"{path}:{number}: a line longer than {MAX_LINE_BYTES} bytes"
        raw = raw.lstrip()
        if not (raw.startswith(b"v ") or raw.startswith(b"v\t")):
            continue
        vertex += 1
        where = f"{path}:{number}: vertex {vertex}"
        words = raw.split()[1:4]
        try:
            values = [float(w) for w in words]
        except ValueError:
            return f"{where}: {_shown(raw)} is not three numbers"
        if len(values) < 3:
            return f"{where}: {_shown(raw)} is not three numbers"
        if not all(math.isfinite(v) for v in values):
            return f"{where}: {_shown(raw)} is not finite"
        if max(abs(v) for v in values) > MAX_VERTEX:
            return f"{where}: {_shown(raw)} is beyond {MAX_VERTEX:g} in the file's units"
        if limit_m is not None and max(abs(v * s) for v, s in zip(values, scale)) > limit_m:
            return (f"{where}: {_shown(raw)} scaled by {list(scale)} lies beyond {limit_m:g} m "
                    "of the mesh's origin")
    return None


def _shown(raw: bytes) -> str:
    text = raw.decode("utf-8", "replace").strip()
    return repr(text if len(text) <= 60 else text[:59] + "…")


__all__ = ["MAX_LINE_BYTES", "MAX_MESH_BYTES", "MAX_VERTEX", "obj_vertex_problem"]
