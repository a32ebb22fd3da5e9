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
from toolbox.bundle.types import KIND_CLASSES

BUNDLE_SCHEMA = 1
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
            or manifest["schema"] != BUNDLE_SCHEMA:
        raise BundleError(f"{path}: not a bundle manifest of schema {BUNDLE_SCHEMA}")
    _check_fields(manifest, path)
    return manifest


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:59] + "…"


def _check_fields(manifest: dict, path: Path) -> None:
    def fail(key: str, problem: str):
        raise BundleError(f"{path}: {key}: {problem}")

    missing = [key for key in FIELDS if key not in manifest]
    unknown = sorted(set(manifest) - set(FIELDS))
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
        if not safe_name(name) or not (name.endswith(".skops") or name.startswith("data_")):
            fail("files", f"{_shown(name)} is not a plain .skops or data_ file name inside the bundle")
        if not isinstance(digest, str) or not _SHA256.match(digest):
            fail(f"files.{name}", f"expected 64 lowercase hex digits, found {_shown(digest)}")
    _check_methods(manifest, fail)


def _check_methods(manifest: dict, fail) -> None:
    methods = manifest["methods"]
    if not isinstance(methods, list):
        fail("methods", f"expected a list of method entries, found {_shown(methods)}")
    names = set()
    for index, entry in enumerate(methods):
        key = f"methods[{index}]"
        if not isinstance(entry, dict) or set(entry) != set(METHOD_FIELDS):
            fail(key, f"expected an object of {sorted(METHOD_FIELDS)}, found {_shown(entry)}")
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
        if entry["file"] not in manifest["files"] or not entry["file"].endswith(".skops"):
            fail(f"{key}.file", f"{_shown(entry['file'])} is not a .skops file listed in files")
        n_fit, n_predict = entry["n_fit"], entry["n_predict"]
        if not 0 <= n_fit <= n_predict <= len(manifest["action_ids"]) or n_predict < 1:
            fail(key, "n_fit and n_predict must satisfy 0 <= n_fit <= n_predict <= the number of "
                      "action_ids, n_predict >= 1")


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
