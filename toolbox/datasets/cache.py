"""Where fetched datasets live, and the manifest that proves a folder is complete and unchanged.

The cache root is ``$TOOLBOX_DATA`` if set, else ``$XDG_CACHE_HOME/toolbox``, else
``~/.cache/toolbox``; a dataset is the folder ``<root>/<name>/``. A folder is only ever moved
into place whole (:mod:`toolbox.datasets.fetch`), with its :data:`MANIFEST` (the sha256 of every
file in it) written last, so a folder with a manifest is a finished fetch.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from toolbox.datasets.catalog import dataset
from toolbox.safe_files import FileProblem, copy_at_most, open_regular, read_json

MANIFEST = "manifest.json"
MAX_FILE_BYTES = 64 << 20
"""Largest file of a dataset folder (the largest kept one is 2.3 MB)."""
MAX_MANIFEST_BYTES = 16 << 20
"""Largest manifest (the MotionBenchMaker one lists 2862 files in 330 KB)."""


class DatasetError(ValueError):
    """A dataset cannot be fetched or used: one line that says what to do."""


class DatasetNotFound(DatasetError, FileNotFoundError):
    """The dataset has not been fetched into the cache."""


def cache_root() -> Path:
    """``$TOOLBOX_DATA``, else ``$XDG_CACHE_HOME/toolbox``, else ``~/.cache/toolbox``."""
    if os.environ.get("TOOLBOX_DATA"):
        return Path(os.environ["TOOLBOX_DATA"]).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"  # the spec ignores a relative one
    return base / "toolbox"


def dataset_path(name: str) -> Path:
    """The folder of the fetched dataset ``name``; :class:`DatasetNotFound` if it is not there.

    Cheap (no checksums): it is what scenarios call. ``python -m toolbox.datasets fetch NAME``
    verifies every file.
    """
    entry = dataset(name)
    folder = cache_root() / entry.name
    if not (folder / MANIFEST).is_file():
        raise DatasetNotFound(f"dataset {entry.name!r} not found in {folder}; run "
                              f"`python -m toolbox.datasets fetch {entry.name}`")
    return folder


def file_sha256(path: Path) -> str:
    """The sha256 of a regular file of at most :data:`MAX_FILE_BYTES`
    (:class:`~toolbox.safe_files.FileProblem` for anything else)."""
    digest = hashlib.sha256()
    with open_regular(path, MAX_FILE_BYTES, "dataset file") as handle:
        copy_at_most(handle, None, MAX_FILE_BYTES, digest)
    return digest.hexdigest()


def write_manifest(folder: Path, source: dict) -> int:
    """Write :data:`MANIFEST` for every file below ``folder``; the number of files."""
    files = {p.relative_to(folder).as_posix(): file_sha256(p)
             for p in sorted(folder.rglob("*")) if p.is_file() and p.name != MANIFEST}
    text = json.dumps({"source": source, "files": files}, indent=1, sort_keys=True) + "\n"
    (folder / MANIFEST).write_text(text, encoding="utf-8")
    return len(files)


def verify(folder: Path, sha256: str | None = None) -> tuple[int, list[str]]:
    """The number of files the manifest of ``folder`` lists and its problems (empty: all good).

    ``sha256``, if given, must be the archive the manifest says the folder came from.
    """
    try:
        manifest = read_json(folder / MANIFEST, MAX_MANIFEST_BYTES, "manifest")
        files, source = dict(manifest["files"]), dict(manifest["source"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return 0, [f"{folder / MANIFEST}: unreadable manifest ({exc})"]
    problems = []
    if sha256 is not None and source.get("sha256") != sha256:
        problems.append(f"made from another archive (sha256 {source.get('sha256')}, expected {sha256})")
    for rel, expected in files.items():
        path = folder / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            problems.append(f"{rel}: not a path inside the folder")
        elif not path.is_file() or path.is_symlink():
            problems.append(f"{rel}: missing")
        else:
            try:
                if file_sha256(path) != expected:
                    problems.append(f"{rel}: changed (sha256 differs from the manifest)")
            except FileProblem as problem:
                problems.append(f"{rel}: {problem.message}")
    return len(files), problems
