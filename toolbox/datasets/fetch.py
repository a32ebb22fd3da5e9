"""Fetching a dataset: download the pinned archive, verify it, keep only what is needed.

:func:`fetch` is idempotent: a folder already in the cache whose manifest verifies is left
alone. Otherwise the archive (or a local copy, ``archive=``) is checked against the sha256
pinned in :mod:`toolbox.datasets.catalog` before anything is unpacked, the wanted members are
copied into a temporary folder next to the target (never with ``tarfile.extract``: each
member's name is checked and mapped to a path below the folder, links and devices are refused,
and ``tarfile.data_filter`` is asked too where Python has it), the manifest is written last,
and the folder is renamed into place.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import shutil
import sys
import tarfile
import tempfile
import urllib.request
from pathlib import Path, PurePosixPath
from typing import Callable, TextIO

from toolbox.datasets.cache import MANIFEST, DatasetError, cache_root, verify, write_manifest
from toolbox.datasets.catalog import Dataset, dataset

MAX_MEMBER_BYTES = 64 << 20
"""Largest single file kept from an archive (the largest wanted one is 2.3 MB)."""
_PROBLEM = re.compile(r"problems/([A-Za-z0-9_.-]+)/([A-Za-z0-9_.-]+\.yaml)")
PACKAGE_XML = """<?xml version="1.0"?>
<!-- Written by toolbox.datasets: the URDFs here say package://meshes/..., so this folder is
     the package "meshes" (add this file to a Drake PackageMap, one robot's at a time). -->
<package format="2">
  <name>meshes</name>
  <version>0.0.0</version>
  <description>Meshes of the {robot} from vamp-planner's resources/{robot}.</description>
  <maintainer email="none@example.com">toolbox.datasets</maintainer>
  <license>{license}</license>
</package>
"""


def fetch(name: str, *, archive: Path | None = None, out: TextIO | None = None) -> Path:
    """Put dataset ``name`` into the cache (unless it is there and verifies); its folder.

    Messages (and the download's progress) go to ``out``, by default ``sys.stderr``.
    """
    out = sys.stderr if out is None else out
    entry = dataset(name)
    root = cache_root()
    target = root / entry.name
    if (target / MANIFEST).is_file():
        count, problems = verify(target, entry.sha256)
        if not problems:
            print(f"{entry.name} is already in {target} ({count} files verified)", file=out)
            return target
        print(f"{target} does not verify ({problems[0]}{' …' if len(problems) > 1 else ''}); "
              "fetching it again", file=out)
    root.mkdir(parents=True, exist_ok=True)
    data = _archive_bytes(entry, archive, root, out)
    staging = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", dir=root))
    try:
        _unpack(entry, data, staging)
        count = write_manifest(staging, {"url": entry.url, "sha256": entry.sha256,
                                         "license": entry.license})
        _move_into_place(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(f"{entry.name}: sha256 {entry.sha256} verified; {count} files in {target}", file=out)
    return target


# --- the archive -----------------------------------------------------------------------------
def _archive_bytes(entry: Dataset, archive: Path | None, root: Path, out: TextIO) -> bytes:
    """The archive's bytes, from ``archive`` or downloaded, once its sha256 is the pinned one."""
    if archive is not None:
        try:
            data = Path(archive).read_bytes()
        except OSError as exc:
            raise DatasetError(f"{archive}: cannot read the archive ({exc.strerror or exc})") from None
        where = str(archive)
    else:
        data, where = _download(entry, out), entry.url
    digest = hashlib.sha256(data).hexdigest()
    if digest != entry.sha256:
        raise DatasetError(f"{entry.filename}: sha256 mismatch: expected {entry.sha256}, got {digest} "
                           f"(from {where}); nothing was installed")
    return data


def _download(entry: Dataset, out: TextIO) -> bytes:
    request = urllib.request.Request(entry.url, headers={"User-Agent": "toolbox.datasets"})
    chunks, done = [], 0
    progress = _Progress(entry.filename, entry.size_bytes, out)
    try:
        with urllib.request.urlopen(request, timeout=60) as response:
            while block := response.read(1 << 20):
                chunks.append(block)
                done += len(block)
                if done > 2 * entry.size_bytes:
                    raise DatasetError(f"{entry.url}: more than twice the expected {entry.size_bytes} "
                                       "bytes; stopped")
                progress.update(done)
    except OSError as exc:  # URLError, timeouts, resets
        progress.close(done)
        reason = getattr(exc, "reason", None) or exc
        raise DatasetError(f"{entry.url}: download failed ({reason}); try again, or download the "
                           "file yourself and pass it with --archive FILE") from None
    progress.close(done)
    return b"".join(chunks)


class _Progress:
    """``downloading NAME: 12.0/65.5 MB (18%)``: rewritten in place on a terminal, else every 25%."""

    def __init__(self, label: str, total: int, out: TextIO) -> None:
        self.label, self.total, self.out = label, total, out
        self.tty, self.shown = out.isatty(), -1

    def text(self, done: int) -> str:
        return (f"downloading {self.label}: {done / 1e6:.1f}/{self.total / 1e6:.1f} MB "
                f"({min(100, 100 * done // max(self.total, 1))}%)")

    def update(self, done: int) -> None:
        step = min(100, 100 * done // max(self.total, 1)) // (1 if self.tty else 25)
        if step != self.shown:
            self.shown = step
            print(("\r" if self.tty else "") + self.text(done), end="" if self.tty else "\n",
                  file=self.out, flush=True)

    def close(self, done: int) -> None:
        if self.tty and self.shown >= 0:
            print(file=self.out)


# --- unpacking -------------------------------------------------------------------------------
def _unpack(entry: Dataset, data: bytes, staging: Path) -> None:
    """Copy the wanted members of the archive into ``staging``."""
    try:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:*") as outer:
            for member in outer:
                rel = _relative(member.name, entry.archive_root)
                if rel is None:
                    continue
                keep = _destination(entry, rel)
                if keep is None:
                    continue
                payload = _read_member(outer, member, entry.filename)
                if keep.name == "problems.tar.bz2":
                    _unpack_problems(payload, staging / keep.parent, f"{entry.filename}:{member.name}")
                else:
                    _write(staging, keep, payload)
    except (tarfile.TarError, EOFError, OSError, ValueError) as exc:
        if isinstance(exc, DatasetError):
            raise
        if getattr(exc, "errno", None) is not None:  # the disk, not the archive (gzip's errors have none)
            raise DatasetError(f"cannot write into {staging} ({exc.strerror or exc})") from None
        raise DatasetError(f"{entry.filename}: corrupt archive ({exc})") from None
    for robot in entry.robots:
        if not (staging / robot).is_dir():
            raise DatasetError(f"{entry.filename}: no resources/{robot}/ in the archive")
        if (staging / robot / "meshes").is_dir():
            _write(staging, PurePosixPath(robot, "meshes", "package.xml"),
                   PACKAGE_XML.format(robot=robot, license=entry.license).encode())


def _relative(name: str, root: str) -> PurePosixPath | None:
    """The member's path below ``root``, or None outside it; an error for a hostile name."""
    path = PurePosixPath(name)
    if path.is_absolute() or ".." in path.parts or "\\" in name or "\0" in name:
        raise DatasetError(f"refusing archive member {name!r}: an absolute path or one with '..'")
    if not path.parts or path.parts[0] != root:
        return None
    return PurePosixPath(*path.parts[1:]) if len(path.parts) > 1 else None


def _destination(entry: Dataset, rel: PurePosixPath) -> PurePosixPath | None:
    """Where below the dataset folder member ``rel`` goes, or None to skip it."""
    if rel.as_posix() == entry.license_file:
        return PurePosixPath("LICENSE.txt")
    parts = rel.parts
    if len(parts) >= 3 and parts[0] == "resources" and parts[1] in entry.robots:
        return PurePosixPath(*parts[1:])
    return None


def _read_member(archive: tarfile.TarFile, member: tarfile.TarInfo, label: str) -> bytes | None:
    """The bytes of a regular file member; None for a folder; an error for anything else."""
    if hasattr(tarfile, "data_filter"):  # Python >= 3.11.4 / 3.12: the 'data' extraction filter
        try:
            tarfile.data_filter(member, "/nonexistent-destination")
        except tarfile.FilterError as exc:
            raise DatasetError(f"{label}: refusing archive member {member.name!r} ({exc})") from None
    if member.isdir():
        return None
    if not member.isfile():
        raise DatasetError(f"{label}: refusing archive member {member.name!r}: a link or special "
                           "file, not a regular file")
    if member.size > MAX_MEMBER_BYTES:
        raise DatasetError(f"{label}: refusing archive member {member.name!r}: {member.size} bytes "
                           f"(more than {MAX_MEMBER_BYTES})")
    handle = archive.extractfile(member)
    return b"" if handle is None else handle.read()


def _unpack_problems(data: bytes | None, folder: Path, label: str) -> None:
    """``problems/<family>_<robot>/NAME.yaml`` of a problems archive into ``folder/problems/<family>/``."""
    if data is None:
        return
    suffix = f"_{folder.name}"
    try:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:bz2") as inner:
            for member in inner:
                _relative(member.name, "problems")  # refuses hostile names
                payload = _read_member(inner, member, label)
                if payload is None:
                    continue
                match = _PROBLEM.fullmatch(member.name)
                if match is None:
                    raise DatasetError(f"{label}: unexpected member {member.name!r} (expected "
                                       "problems/<family>/<file>.yaml)")
                family = match[1].removesuffix(suffix)
                _write(folder.parent, PurePosixPath(folder.name, "problems", family, match[2]), payload)
    except (tarfile.TarError, EOFError, OSError, ValueError) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(f"{label}: corrupt problem archive ({exc})") from None


def _write(staging: Path, rel: PurePosixPath, payload: bytes | None) -> None:
    if payload is None:
        return
    path = staging.joinpath(*rel.parts)
    if staging.resolve() not in path.resolve().parents:  # belt and braces after _relative
        raise DatasetError(f"refusing to write {rel} outside {staging}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(payload)


def _move_into_place(staging: Path, target: Path, replace: Callable = os.replace) -> None:
    """Rename ``staging`` to ``target``; an old ``target`` is moved aside first, then removed."""
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        replace(target, old / target.name)
    try:
        replace(staging, target)
    except OSError:
        if target.is_dir() and (target / MANIFEST).is_file():  # a concurrent fetch finished first
            return
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
