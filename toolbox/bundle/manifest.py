"""A saved model bundle's ``manifest.json`` and data files, checked before anything uses them.

:func:`read_manifest` reads the manifest once (a regular file, no symlink, at most
:data:`~toolbox.bundle.read.MAX_MANIFEST_BYTES`), parses it within a nesting cap and checks
the type of every field the toolbox reads - the versions, each method's entry, the file
checksums, the action and reference ids, the slots and the objective - so that a field of the
wrong type is one :class:`~toolbox.bundle.read.BundleError` naming the file and the key, not
an error deep inside the loading. Every file name in it must be a plain name inside the bundle
(``X.skops`` for a method, ``data_*`` for a data file). :func:`check_files` checks the data
files the bundle carries against their checksums, refusing links and special files.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from toolbox.bundle.read import (
    MAX_DATA_BYTES,
    MAX_MANIFEST_BYTES,
    BundleError,
    file_sha256,
    nested_deeper,
    read_bytes,
    safe_name,
)
from toolbox.bundle.arrays import ARRAY_NAME, REFIT_FILE
from toolbox.bundle.types import KIND_CLASSES

BUNDLE_SCHEMA = 2
"""Schema of the bundles a run writes: schema 1 plus refit data, training scores and the
default method. A bundle of schema 1 (before portable bundles) still loads."""
SCHEMAS = (1, 2)
MANIFEST = "manifest.json"
STRICT_VERSIONS = ("toolbox", "scikit-learn")
"""Versions a bundle must match to load (estimators are objects of these packages); numpy and
Drake versions are recorded only."""
MAX_DEPTH = 64
"""Deepest nesting of lists and objects in a manifest (the committed reports' reach 9)."""
FIELDS = ("action_ids", "domain", "evaluation_key", "files", "methods", "objective",
          "reference_ids", "scenario", "scenario_hash", "schema", "slots", "versions")
METHOD_FIELDS = {"name": str, "kind": str, "role": str, "file": str, "features": str,
                 "n_fit": int, "n_predict": int}
PORTABLE_FIELDS = ("default_method",)
"""Fields a manifest of schema 2 has besides :data:`FIELDS`."""
PORTABLE_METHOD_FIELDS = ("refit", "training_score")
"""Fields a method entry of schema 2 has besides :data:`METHOD_FIELDS` (each may be null)."""
REFIT_FIELDS = ("file", "spec", "random_state", "inputs", "outcomes", "verify_inputs", "verify_lists")
_SHA256 = re.compile(r"[0-9a-f]{64}\Z")


def read_manifest(folder: Path) -> dict:
    """The checked manifest of the bundle ``folder``."""
    path = Path(folder) / MANIFEST
    try:
        raw = read_bytes(Path(folder), MANIFEST, MAX_MANIFEST_BYTES, "manifest")
    except FileNotFoundError:
        raise BundleError(f"{path}: not found; a bundle is the model/ folder a run writes "
                          "(python -m toolbox.run SCENARIO.yaml)") from None
    try:
        manifest = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise BundleError(f"{path}: not a bundle manifest (truncated or corrupt: {str(exc)[:120]})") from None
    if nested_deeper(manifest, MAX_DEPTH):
        raise BundleError(f"{path}: not a bundle manifest (nested deeper than {MAX_DEPTH} levels)")
    if not isinstance(manifest, dict) or type(manifest.get("schema")) is not int \
            or manifest["schema"] not in SCHEMAS:
        raise BundleError(f"{path}: not a bundle manifest of schema {' or '.join(map(str, SCHEMAS))}")
    _check_fields(manifest, path)
    return manifest


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:59] + "…"


def _check_fields(manifest: dict, path: Path) -> None:
    def fail(key: str, problem: str):
        raise BundleError(f"{path}: {key}: {problem}")

    fields = FIELDS + (PORTABLE_FIELDS if manifest["schema"] >= 2 else ())
    missing = [key for key in fields if key not in manifest]
    unknown = sorted(set(manifest) - set(fields))
    if missing or unknown:
        fail(missing[0] if missing else unknown[0],
             "missing" if missing else "not a field of a bundle manifest")
    versions = manifest["versions"]
    if not isinstance(versions, dict) or not all(isinstance(v, str) or v is None for v in versions.values()):
        fail("versions", "expected an object of package names to version strings (or null), "
                         f"found {_shown(versions)}")
    for package in STRICT_VERSIONS:
        if package not in versions:
            fail(f"versions.{package}", "missing")
    for key in ("action_ids", "reference_ids"):
        ids = manifest[key]
        if not isinstance(ids, list) or not all(isinstance(i, str) for i in ids):
            fail(key, f"expected a list of strings, found {_shown(ids)}")
    for key in ("scenario_hash", "domain"):
        if not isinstance(manifest[key], str):
            fail(key, f"expected a string, found {_shown(manifest[key])}")
    if not isinstance(manifest["scenario"], dict):
        fail("scenario", f"expected an object, found {_shown(manifest['scenario'])}")
    slots = manifest["slots"]
    if type(slots) is not int or slots < 1:
        fail("slots", f"expected a positive integer, found {_shown(slots)}")
    objective = manifest["objective"]
    if not isinstance(objective, dict) or set(objective) != {"kind", "normalizer"} \
            or not isinstance(objective["kind"], str) \
            or not (objective["normalizer"] is None or type(objective["normalizer"]) in (int, float)):
        fail("objective", f"expected {{kind: string, normalizer: number or null}}, found {_shown(objective)}")
    files = manifest["files"]
    if not isinstance(files, dict):
        fail("files", f"expected an object of file names to SHA-256 digests, found {_shown(files)}")
    for name, digest in files.items():
        if not safe_name(name) or not (name.endswith(".skops") or name.startswith("data_")
                                       or name == REFIT_FILE):
            fail("files", f"{_shown(name)} is not a plain .skops, data_ or {REFIT_FILE} file name "
                          "inside the bundle")
        if not isinstance(digest, str) or not _SHA256.match(digest):
            fail(f"files.{name}", f"expected 64 lowercase hex digits, found {_shown(digest)}")
    _check_methods(manifest, fail)
    if manifest["schema"] >= 2:
        default = manifest["default_method"]
        names = [m["name"] for m in manifest["methods"]]
        if default not in names and not (default is None and not names):
            fail("default_method", f"{_shown(default)} names no method of the bundle")


def _check_methods(manifest: dict, fail) -> None:
    methods = manifest["methods"]
    if not isinstance(methods, list):
        fail("methods", f"expected a list of method entries, found {_shown(methods)}")
    names = set()
    portable = manifest["schema"] >= 2
    expected = set(METHOD_FIELDS) | (set(PORTABLE_METHOD_FIELDS) if portable else set())
    for index, entry in enumerate(methods):
        key = f"methods[{index}]"
        if not isinstance(entry, dict) or set(entry) != expected:
            fail(key, f"expected an object of {sorted(expected)}, found {_shown(entry)}")
        for field, kind in METHOD_FIELDS.items():
            if type(entry[field]) is not kind:
                fail(f"{key}.{field}", f"expected {'a string' if kind is str else 'an integer'}, "
                                       f"found {_shown(entry[field])}")
        if entry["name"] in names or not entry["name"]:
            fail(f"{key}.name", f"{_shown(entry['name'])} is empty or names an earlier method too")
        names.add(entry["name"])
        if entry["kind"] not in KIND_CLASSES:
            fail(f"{key}.kind", f"{_shown(entry['kind'])} is not a kind a bundle saves "
                                f"({', '.join(KIND_CLASSES)})")
        if entry["role"] not in ("learned", "baseline") or entry["features"] not in ("X", "F"):
            fail(key, "role must be learned or baseline and features X or F")
        refit = entry.get("refit")
        if not safe_name(entry["file"]) or not entry["file"].endswith(".skops") \
                or (entry["file"] not in manifest["files"] and refit is None):
            fail(f"{key}.file", f"{_shown(entry['file'])} is not a .skops file listed in files")
        if portable:
            _check_portable(entry, key, manifest, fail)
        n_fit, n_predict = entry["n_fit"], entry["n_predict"]
        if not 0 <= n_fit <= n_predict <= len(manifest["action_ids"]) or n_predict < 1:
            fail(key, "n_fit and n_predict must satisfy 0 <= n_fit <= n_predict <= the number of "
                      "action_ids, n_predict >= 1")


def _check_portable(entry: dict, key: str, manifest: dict, fail) -> None:
    """A method entry's refit object and training score (schema 2)."""
    score = entry["training_score"]
    if score is not None and (type(score) not in (int, float) or not math.isfinite(score)):
        fail(f"{key}.training_score", f"expected a finite number or null, found {_shown(score)}")
    refit = entry["refit"]
    if refit is None:
        return
    if not isinstance(refit, dict) or set(refit) != set(REFIT_FIELDS):
        fail(f"{key}.refit", f"expected null or an object of {sorted(REFIT_FIELDS)}, found {_shown(refit)}")
    if refit["file"] != REFIT_FILE or REFIT_FILE not in manifest["files"]:
        fail(f"{key}.refit.file", f"expected {REFIT_FILE!r} listed in files, found {_shown(refit['file'])}")
    if not isinstance(refit["spec"], dict):
        fail(f"{key}.refit.spec", f"expected an object, found {_shown(refit['spec'])}")
    seed = refit["random_state"]
    if type(seed) is not int or not 0 <= seed < 2**32:
        fail(f"{key}.refit.random_state", f"expected an integer in [0, 2**32), found {_shown(seed)}")
    for field in REFIT_FIELDS[3:]:
        if not isinstance(refit[field], str) or not ARRAY_NAME.match(refit[field]):
            fail(f"{key}.refit.{field}", f"expected an array name a<number>, found {_shown(refit[field])}")


def check_files(folder: Path, manifest: dict, names: list[str]) -> None:
    """The data files ``names`` must be listed, regular files inside the bundle and unchanged."""
    for name in names:
        digest = manifest["files"].get(name)
        path = Path(folder) / name
        if digest is None:
            raise BundleError(f"{path}: not listed in the manifest")
        try:
            actual = file_sha256(Path(folder), name, MAX_DATA_BYTES, "data file")
        except FileNotFoundError:
            raise BundleError(f"{path}: listed in the manifest but missing") from None
        if actual != digest:
            raise BundleError(f"{path}: checksum mismatch (the file was changed after the run wrote it)")
