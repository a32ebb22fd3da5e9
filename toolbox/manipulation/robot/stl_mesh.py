"""STL meshes converted once to OBJ, the format Drake takes the convex hull of.

Drake reads collision meshes only as ``.obj``, ``.vtk`` or ``.gltf``; robot files in the wild
(the MotionBenchMaker UR5, example-robot-data) ship STL. :func:`obj_for_stl` reads a binary or
ASCII STL file with ``trimesh`` (its STL reader only: numpy parsing, nothing dispatched on the
file's contents, nothing run), checks it and writes its triangles as an OBJ file in
:func:`cache_folder`, named by the sha256 of the STL's bytes: every later load, in any run or
process, finds the OBJ by the hash and converts nothing. The cache lies beside the fetched
datasets (``<cache root>/meshes/``) rather than in a run's output folder because the same
robot is loaded by every run, by ``toolbox.view`` and by tests, none of which share an output
folder; a converted file is written under a temporary name and renamed into place, so workers
converting the same mesh at once never see half a file.

Reading is bounded like every file a scenario names: at most :data:`MAX_STL_BYTES` bytes and
:data:`MAX_STL_TRIANGLES` triangles (counted from the binary header or the ASCII ``endfacet``
lines before anything is parsed); a file that is neither a whole binary STL nor an ASCII one,
has no triangles, or has a vertex that is not finite or beyond
:data:`~toolbox.manipulation.robot.mesh_check.MAX_VERTEX` is a
:class:`~toolbox.safe_files.FileProblem` (``PATH: what is wrong``, one line).
"""

from __future__ import annotations

import functools
import hashlib
import io
import logging
import os
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from toolbox.manipulation.robot.mesh_check import MAX_VERTEX
from toolbox.manipulation.robot.model_files import MAX_MESH_BYTES
from toolbox.manipulation.robot.packages import first_line
from toolbox.safe_files import FileProblem, check_regular_file, read_bytes

MAX_STL_BYTES = MAX_MESH_BYTES
"""Largest STL file converted (the UR5's largest, its force-torque sensor, is 2.2 MB)."""
MAX_STL_TRIANGLES = 1_000_000
"""Most triangles of one STL file (the UR5's largest has 43 473)."""
CONVERSION_VERSION = 1
"""Part of every cache key: a change of the OBJ written here renames every converted file."""
_HEADER = 84
_TRIANGLE = 50
_LOG = logging.getLogger(__name__)

conversions = 0
"""STL files parsed and written as OBJ by this process (cache hits are not counted)."""


def cache_folder() -> Path:
    """``<cache root>/meshes``: the converted meshes (the root of
    :func:`toolbox.datasets.cache.cache_root`, ``$TOOLBOX_DATA`` if set)."""
    from toolbox.datasets.cache import cache_root

    return cache_root() / "meshes"


def obj_for_stl(path) -> Path:
    """The OBJ file of the triangles of the STL file ``path``, converted on first use.

    Raises :class:`~toolbox.safe_files.FileProblem` naming ``path`` for a file that cannot be
    read or is not a usable STL, and naming the cache folder when it cannot be written.
    """
    status = check_regular_file(path, MAX_STL_BYTES, "STL mesh")
    real = os.path.realpath(path)
    digest = _digest(real, status.st_size, status.st_mtime_ns, status.st_ino)
    target = cache_folder() / f"{digest}.obj"
    try:
        check_regular_file(target, 16 * MAX_STL_BYTES, "converted mesh")
        return target  # converted before, by this process or another
    except FileProblem as problem:
        if not problem.missing:
            raise
    data = read_bytes(real, MAX_STL_BYTES, "STL mesh")
    started = time.perf_counter()
    vertices, faces = stl_triangles(data, path)
    target = cache_folder() / f"{_key(data)}.obj"  # the bytes read (the file may have changed)
    _write_obj(target, vertices, faces, Path(path).name)
    global conversions
    conversions += 1
    _LOG.info("converted %s (%d triangles) to %s in %.2f s", path, len(faces), target,
              time.perf_counter() - started)
    return target


@functools.lru_cache(maxsize=1024)
def _digest(path: str, size: int, mtime_ns: int, inode: int) -> str:
    """The cache key of one version of a file (the arguments after ``path`` are the memo's)."""
    return _key(read_bytes(path, MAX_STL_BYTES, "STL mesh"))


def _key(data: bytes) -> str:
    digest = hashlib.sha256(b"stl->obj %d\n" % CONVERSION_VERSION)
    digest.update(data)
    return digest.hexdigest()


def stl_triangles(data: bytes, path) -> tuple[np.ndarray, np.ndarray]:
    """The distinct vertices (float64, ``(V, 3)``) and triangles (indices, ``(F, 3)``) of the
    STL bytes ``data``; :class:`~toolbox.safe_files.FileProblem` naming ``path`` if unusable."""
    from trimesh.exchange.stl import load_stl

    triangles = _triangle_count(data, path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's partial read of a bad number is a warning
            loaded = load_stl(io.BytesIO(data))
    except Exception as error:  # noqa: BLE001 - any failure of the reader is a bad file
        raise FileProblem(path, f"not a readable STL file ({first_line(error)})") from None
    parts = list(loaded["geometry"].values()) if "geometry" in loaded else [loaded]
    corners = (np.concatenate([np.asarray(p["vertices"], dtype=float)[np.asarray(p["faces"])]
                               for p in parts]).reshape(-1, 3) if parts else np.zeros((0, 3)))
    if len(corners) != 3 * triangles:
        raise FileProblem(path, f"not a readable STL file ({triangles} facets, but "
                                f"{len(corners)} vertices could be read, not {3 * triangles})")
    if triangles == 0:
        raise FileProblem(path, "the STL file has no triangles")
    bad = ~np.isfinite(corners).all(axis=1) | (np.abs(corners) > MAX_VERTEX).any(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        what = ("is not finite" if not np.isfinite(corners[i]).all()
                else f"is beyond {MAX_VERTEX:g} in the file's units")
        raise FileProblem(path, f"triangle {i // 3 + 1}: vertex {corners[i].tolist()} {what}")
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    return vertices, index.reshape(-1, 3)


def _triangle_count(data: bytes, path) -> int:
    """The triangles the file says it has (binary header, or ASCII ``endfacet`` lines), at
    most :data:`MAX_STL_TRIANGLES`; read before the file is parsed."""
    if len(data) >= _HEADER:
        count = int.from_bytes(data[80:_HEADER], "little")
        if len(data) == _HEADER + _TRIANGLE * count:
            return _at_most(count, path)
    if data.lstrip()[:5].lower() != b"solid":
        count = int.from_bytes(data[80:_HEADER], "little") if len(data) >= _HEADER else 0
        raise FileProblem(path, f"not an STL file: {len(data)} bytes do not make a binary STL "
                                f"(its header counts {count} triangles, {_HEADER} + "
                                f"{_TRIANGLE} x {count} bytes) and it does not start with "
                                "'solid' as an ASCII STL does")
    return _at_most(data.lower().count(b"endfacet"), path)


def _at_most(count: int, path) -> int:
    if count > MAX_STL_TRIANGLES:
        raise FileProblem(path, f"the STL file has {count} triangles; a mesh has at most "
                                f"{MAX_STL_TRIANGLES}")
    return count


def _write_obj(target: Path, vertices: np.ndarray, faces: np.ndarray, source: str) -> None:
    """Write the OBJ file whole under a temporary name, then rename it to ``target``."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=".", suffix=".obj.part")
        try:
            os.fchmod(handle, 0o644)  # as any file the cache holds, not mkstemp's 0600
            with os.fdopen(handle, "w", encoding="ascii") as file:
                file.write(f"# {source}, converted from STL by the toolbox\n")
                np.savetxt(file, vertices, fmt="v %.17g %.17g %.17g")
                np.savetxt(file, faces + 1, fmt="f %d %d %d")
            os.replace(temporary, target)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
    except OSError as error:
        raise FileProblem(target.parent, f"cannot write the converted mesh "
                                         f"({error.strerror or error}); set TOOLBOX_DATA to a "
                                         "writable folder") from None


__all__ = ["CONVERSION_VERSION", "MAX_STL_BYTES", "MAX_STL_TRIANGLES", "cache_folder", "obj_for_stl",
           "stl_triangles"]
