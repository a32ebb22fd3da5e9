"""The refit data of a saved model bundle (``refit.npz``), read as data and checked.

A bundle stores, for every method it can refit, the arrays the method was fitted on and a few
test environments' inputs with the lists the run predicted for them, in one ``.npz`` zip of
plain ``.npy`` arrays (``a0.npy``, ``a1.npy``, ...). :func:`read_arrays` reads it once with the
bounded, no-link reader of :mod:`toolbox.bundle.read`, checks its checksum, its zip structure
and every member's header (numbers only, data exactly as long as the header says) on those
bytes before numpy loads them with ``allow_pickle=False``. :func:`check_refit_arrays` checks
the shapes and dtypes one method's entry names against what the method reads.
"""

from __future__ import annotations

import hashlib
import io
import re
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from toolbox.bundle.read import (
    BundleError,
    _check_end_record,
    _check_members,
    _read_array,
    read_bytes,
)

REFIT_FILE = "refit.npz"
MAX_BUNDLE_BYTES = 25_000_000
"""Largest bundle a run writes (all its files): large ``.skops`` files are left out first
(their methods refit on load), then the refit data of the methods with the largest arrays."""
MAX_REFIT_BYTES = MAX_BUNDLE_BYTES
"""Largest ``refit.npz`` a bundle may carry (read into memory once), and largest total of its
decompressed arrays (a run stores at most that many bytes of arrays, counted uncompressed)."""
ARRAY_NAME = re.compile(r"a[0-9]{1,4}\Z")
_MEMBER = re.compile(r"a[0-9]{1,4}\.npy\Z")
_WHAT = "a refit file"


def write_arrays(arrays: dict[str, np.ndarray]) -> bytes:
    """The bytes of an ``.npz`` of ``arrays`` (deflated, no zip64 records, fixed timestamps)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(array), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, member.getvalue())
    return buffer.getvalue()


def read_arrays(folder: Path, name: str, digest: str) -> dict[str, np.ndarray]:
    """The arrays of the bundle's refit file ``name``, once its checksum, zip and members are
    checked.

    Raises
    ------
    BundleError
        The file is missing, a link, too large, changed, or no zip of plain number arrays.
    """
    path = Path(folder) / name
    try:
        data = read_bytes(Path(folder), name, MAX_REFIT_BYTES, "refit file")
    except FileNotFoundError:
        raise BundleError(f"{path}: listed in the manifest but missing") from None
    if hashlib.sha256(data).hexdigest() != digest:
        raise BundleError(f"{path}: checksum mismatch (the file was changed after the run wrote it)")
    _check_end_record(data, path, _WHAT)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
            _check_members(infos, path, _MEMBER, _WHAT, "a<number>.npy arrays")
            total = 0
            for info in infos:
                with archive.open(info) as member:
                    total += _read_array(member, info.filename, MAX_REFIT_BYTES - total, path,
                                         MAX_REFIT_BYTES)[1]
        with np.load(io.BytesIO(data), allow_pickle=False) as loaded:
            return {key: loaded[key] for key in loaded.files}
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError, RuntimeError,
            OSError, UnicodeDecodeError, struct.error, zlib.error, ValueError) as exc:
        if isinstance(exc, BundleError):
            raise
        raise BundleError(f"{path}: not {_WHAT} (corrupt zip: {str(exc)[:120]})") from None


def check_refit_arrays(arrays: dict[str, np.ndarray], refit: dict, method: dict, slots: int,
                       path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(inputs, outcomes, verify_inputs, verify_lists)`` of one method's refit entry, each
    checked for presence, dtype and shape against what the method reads.

    ``inputs`` is ``(n, d)`` context features (``features: X``) or ``(n, n_fit, d)`` per-action
    features (``F``), floats; ``outcomes`` ``(n, n_fit)`` floats or booleans; ``verify_inputs``
    as ``inputs`` for ``k >= 1`` environments with ``n_predict`` actions for ``F``;
    ``verify_lists`` ``(k, slots)`` integers in ``[0, n_predict)``.
    """
    def fail(key: str, problem: str):
        raise BundleError(f"{path}: {method['name']}: {key}: {problem}")

    picked = []
    for key in ("inputs", "outcomes", "verify_inputs", "verify_lists"):
        if refit[key] not in arrays:
            fail(key, f"the array {refit[key]!r} is not in the file")
        picked.append(arrays[refit[key]])
    inputs, outcomes, verify_inputs, verify_lists = picked
    n_fit, n_predict = method["n_fit"], method["n_predict"]
    per_action = method["features"] == "F"
    for key, array, kinds in (("inputs", inputs, "f"), ("outcomes", outcomes, "fb"),
                              ("verify_inputs", verify_inputs, "f"), ("verify_lists", verify_lists, "iu")):
        if array.dtype.kind not in kinds or array.dtype.fields is not None:
            fail(key, f"holds {array.dtype}, expected "
                      + {"f": "floats", "fb": "floats or booleans", "iu": "integers"}[kinds])
    n, k = (inputs.shape[0] if inputs.ndim else 0), (verify_inputs.shape[0] if verify_inputs.ndim else 0)
    expected = {"inputs": (n, n_fit, None) if per_action else (n, None),
                "outcomes": (n, n_fit),
                "verify_inputs": (k, n_predict, None) if per_action else (k, None),
                "verify_lists": (k, slots)}
    depth = inputs.shape[-1] if inputs.ndim == len(expected["inputs"]) else None
    for key, array in zip(expected, picked):
        shape = tuple(depth if extent is None else extent for extent in expected[key])
        if array.shape != shape or (key in ("inputs", "verify_inputs") and (n < 1 or k < 1)):
            fail(key, f"has the shape {array.shape}, expected {shape} with at least one environment")
    if np.any(verify_lists < 0) or np.any(verify_lists >= n_predict):
        fail("verify_lists", f"lists actions outside [0, {n_predict})")
    return inputs, outcomes, verify_inputs, verify_lists
