"""Fetching a dataset: download the pinned archive, verify it, keep only what is needed.

:func:`fetch` is idempotent: a folder already in the cache whose manifest verifies is left
alone. Otherwise the archive (or a local copy, ``archive=``: a regular file of at most
:data:`MAX_ARCHIVE_BYTES`, refused without opening it if it is a FIFO or a device) is copied
into a private temporary file while its sha256 is computed, and checked against the sha256
pinned in :mod:`toolbox.datasets.catalog` before anything is unpacked; what is unpacked is that
verified copy. The wanted members are copied into a temporary folder next to the target (never
with ``tarfile.extract``: each member's name is checked and mapped to a path below the folder,
links, devices and sparse members are refused, and ``tarfile.data_filter`` is asked too where
Python has it), within bounds counted while reading, whatever the headers say: at most
:data:`MAX_MEMBERS` members, :data:`MAX_MEMBER_BYTES` per kept file (:data:`MAX_PROBLEM_FILE_BYTES`
per problem file), :data:`MAX_UNPACKED_BYTES`
of member contents in all (archive and problem archives, kept or skipped) and
:data:`MAX_HEADER_BYTES` per long-name or pax header. The manifest is written last and the
folder renamed into place; a failure removes the temporary folder and file, so it leaves nothing.
"""

from __future__ import annotations

import bz2
import hashlib
import lzma
import os
import re
import shutil
import sys
import tarfile
import tempfile
import urllib.request
import zlib
from pathlib import Path, PurePosixPath
from typing import BinaryIO, Callable, TextIO

from toolbox.datasets.cache import MANIFEST, MAX_FILE_BYTES, DatasetError, cache_root, verify, write_manifest
from toolbox.datasets.catalog import Dataset, dataset
from toolbox.safe_files import FileProblem, copy_at_most, open_regular, size_text
from toolbox.scenario.reading import MAX_FILE_BYTES as MAX_PROBLEM_YAML_BYTES

MAX_ARCHIVE_BYTES = 256 << 20
"""Largest archive read (the pinned vamp-planner source distribution is 65 MB)."""
MAX_MEMBER_BYTES = MAX_FILE_BYTES
"""Largest single file kept from an archive (the largest wanted one is 2.3 MB)."""
MAX_PROBLEM_FILE_BYTES = MAX_PROBLEM_YAML_BYTES
"""Largest problem file kept (its reader reads at most this; the largest pinned one is 9 KB)."""
MAX_UNPACKED_BYTES = 512 << 20
"""Most bytes of member contents read from an archive and its problem archives together,
kept or skipped (the pinned archive holds 123 MB, its two problem archives 10 MB)."""
MAX_MEMBERS = 20_000
"""Most members of an archive and its problem archives together (the pinned ones: 269, 2 x 1408)."""
MAX_HEADER_BYTES = 1 << 20
"""Largest GNU long-name or pax header block (tarfile reads one whole into memory)."""
_PROBLEM = re.compile(r"problems/([A-Za-z0-9_.-]+)/([A-Za-z0-9_.-]+\.yaml)")
_HEADER_TYPES = (tarfile.GNUTYPE_LONGNAME, tarfile.GNUTYPE_LONGLINK, tarfile.XHDTYPE, tarfile.XGLTYPE,
                 tarfile.SOLARIS_XHDTYPE)
_CORRUPT = (tarfile.TarError, EOFError, OSError, ValueError, zlib.error, lzma.LZMAError)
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
    with tempfile.TemporaryFile(prefix=f".{entry.name}.", suffix=".archive", dir=root) as copy:
        _verified_copy(entry, archive, copy, out)
        staging = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", dir=root))
        try:
            _unpack(entry, copy, staging)
            count = write_manifest(staging, {"url": entry.url, "sha256": entry.sha256,
                                             "license": entry.license})
            _move_into_place(staging, target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    print(f"{entry.name}: sha256 {entry.sha256} verified; {count} files in {target}", file=out)
    return target


# --- the archive -----------------------------------------------------------------------------
def _verified_copy(entry: Dataset, archive: Path | None, copy: BinaryIO, out: TextIO) -> None:
    """Copy the archive (``archive``, or downloaded) into ``copy``, rewound, once its sha256
    is the pinned one."""
    digest = hashlib.sha256()
    if archive is not None:
        try:
            with open_regular(archive, MAX_ARCHIVE_BYTES, "archive") as source:
                size = copy_at_most(source, copy, MAX_ARCHIVE_BYTES, digest)
        except FileProblem as problem:
            raise DatasetError(f"{problem}; nothing was installed") from None
        except OSError as exc:
            raise DatasetError(f"{archive}: cannot read the archive ({exc.strerror or exc})") from None
        if size > MAX_ARCHIVE_BYTES:
            raise DatasetError(f"{archive}: archive is larger than {size_text(MAX_ARCHIVE_BYTES)}; "
                               "nothing was installed")
        where = str(archive)
    else:
        _download(entry, out, copy, digest)
        where = entry.url
    if digest.hexdigest() != entry.sha256:
        raise DatasetError(f"{entry.filename}: sha256 mismatch: expected {entry.sha256}, got "
                           f"{digest.hexdigest()} (from {where}); nothing was installed")
    copy.seek(0)


def _download(entry: Dataset, out: TextIO, copy: BinaryIO, digest) -> None:
    request = urllib.request.Request(entry.url, headers={"User-Agent": "toolbox.datasets"})
    done, limit = 0, min(2 * entry.size_bytes, MAX_ARCHIVE_BYTES)
    progress = _Progress(entry.filename, entry.size_bytes, out)
    try:
        with urllib.request.urlopen(request, timeout=60) as response:
            while block := response.read(1 << 20):
                done += len(block)
                if done > limit:
                    raise DatasetError(f"{entry.url}: more than the expected {entry.size_bytes} "
                                       f"bytes (at most {limit}); stopped")
                digest.update(block)
                copy.write(block)
                progress.update(done)
    except OSError as exc:  # URLError, timeouts, resets
        progress.close(done)
        reason = getattr(exc, "reason", None) or exc
        raise DatasetError(f"{entry.url}: download failed ({reason}); try again, or download the "
                           "file yourself and pass it with --archive FILE") from None
    progress.close(done)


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
class _Budget:
    """What unpacking one archive (with its problem archives) may still read and write."""

    def __init__(self, label: str) -> None:
        self.label, self.members, self.read, self.written = label, 0, 0, 0

    def member(self, member: tarfile.TarInfo, label: str) -> None:
        """Count a member and its contents (kept or skipped, both cost reading them)."""
        self.members += 1
        if self.members > MAX_MEMBERS:
            raise DatasetError(f"{label}: more than {MAX_MEMBERS} archive members; refusing the archive")
        self.read += max(member.size, 0)
        if self.read > MAX_UNPACKED_BYTES:
            raise DatasetError(f"{label}: refusing archive member {member.name!r}: the members hold "
                               f"more than {size_text(MAX_UNPACKED_BYTES)} in all")

    def copy(self, source: BinaryIO, path: Path, name: str, label: str, per_file: int | None = None) -> None:
        """Copy a member's bytes into ``path``, counting them as they are read (at most
        ``per_file`` of them, by default :data:`MAX_MEMBER_BYTES`)."""
        per_file = MAX_MEMBER_BYTES if per_file is None else per_file
        limit = min(per_file, MAX_UNPACKED_BYTES - self.written)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as target:
            done = copy_at_most(source, target, limit)
        self.written += done
        if done > limit:
            cap = (f"{size_text(per_file)} per file" if limit == per_file
                   else f"{size_text(MAX_UNPACKED_BYTES)} in all")
            raise DatasetError(f"{label}: refusing archive member {name!r}: more than {cap}")


class _BoundedTarInfo(tarfile.TarInfo):
    """A member header that refuses, before tarfile reads them, a long-name or pax block of
    more than :data:`MAX_HEADER_BYTES` (tarfile reads one whole into memory) and sparse members
    (whose maps tarfile reads without bound)."""

    def _proc_member(self, archive):
        if self.type == tarfile.GNUTYPE_SPARSE:
            self._refuse_sparse()
        if self.type in _HEADER_TYPES and self.size > MAX_HEADER_BYTES:
            raise DatasetError(f"refusing an archive header block of {self.size} bytes (more than "
                               f"{size_text(MAX_HEADER_BYTES)})")
        return super()._proc_member(archive)

    def _refuse_sparse(self, *args) -> None:
        raise DatasetError(f"refusing archive member {self.name!r}: a sparse file")

    # tarfile's readers of sparse maps (old GNU, and the pax formats 0.0, 0.1 and 1.0)
    _proc_sparse = _proc_gnusparse_00 = _proc_gnusparse_01 = _proc_gnusparse_10 = _refuse_sparse


def _open(source: BinaryIO, mode: str) -> tarfile.TarFile:
    return tarfile.open(fileobj=source, mode=mode, tarinfo=_BoundedTarInfo)


def _unpack(entry: Dataset, archive: BinaryIO, staging: Path) -> None:
    """Copy the wanted members of the archive into ``staging``."""
    budget = _Budget(entry.filename)
    try:
        with _open(archive, "r:*") as outer:
            for member in outer:
                budget.member(member, entry.filename)
                rel = _relative(member.name, entry.archive_root)
                if rel is None:
                    continue
                keep = _destination(entry, rel)
                if keep is None or not _regular_member(member, entry.filename):
                    continue
                with outer.extractfile(member) as source:
                    if keep.name == "problems.tar.bz2":
                        _unpack_problems(source, staging / keep.parent, f"{entry.filename}:{member.name}", budget)
                    else:
                        budget.copy(source, _path(staging, keep), member.name, entry.filename)
    except _CORRUPT as exc:
        if isinstance(exc, DatasetError):
            raise
        if getattr(exc, "errno", None) is not None:  # the disk, not the archive (gzip's errors have none)
            raise DatasetError(f"cannot write into {staging} ({exc.strerror or exc})") from None
        raise DatasetError(f"{entry.filename}: corrupt archive ({exc})") from None
    for robot in entry.robots:
        if not (staging / robot).is_dir():
            raise DatasetError(f"{entry.filename}: no resources/{robot}/ in the archive")
        if (staging / robot / "meshes").is_dir():
            _path(staging, PurePosixPath(robot, "meshes", "package.xml")).write_text(
                PACKAGE_XML.format(robot=robot, license=entry.license), encoding="utf-8")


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


def _regular_member(member: tarfile.TarInfo, label: str) -> bool:
    """True for a regular file member, False for a folder; an error for anything else."""
    if hasattr(tarfile, "data_filter"):  # Python >= 3.11.4 / 3.12: the 'data' extraction filter
        try:
            tarfile.data_filter(member, "/nonexistent-destination")
        except tarfile.FilterError as exc:
            raise DatasetError(f"{label}: refusing archive member {member.name!r} ({exc})") from None
    if member.isdir():
        return False
    if not member.isfile():
        raise DatasetError(f"{label}: refusing archive member {member.name!r}: a link or special "
                           "file, not a regular file")
    if member.size > MAX_MEMBER_BYTES:
        raise DatasetError(f"{label}: refusing archive member {member.name!r}: {member.size} bytes "
                           f"(more than {MAX_MEMBER_BYTES})")
    return True


def _unpack_problems(source: BinaryIO, folder: Path, label: str, budget: _Budget) -> None:
    """``problems/<family>_<robot>/NAME.yaml`` of a problems archive (read as a stream) into
    ``folder/problems/<family>/``."""
    suffix = f"_{folder.name}"
    try:
        # bz2 decompressed here, in bounded steps: tarfile's own stream decompression inflates
        # a whole chunk at once, and a chunk of a bzip2 bomb holds gigabytes
        with bz2.BZ2File(source) as stream, _open(stream, "r|") as inner:
            for member in inner:
                budget.member(member, label)
                _relative(member.name, "problems")  # refuses hostile names
                if not _regular_member(member, label):
                    continue
                if member.size > MAX_PROBLEM_FILE_BYTES:
                    raise DatasetError(f"{label}: refusing archive member {member.name!r}: {member.size} "
                                       f"bytes (more than {MAX_PROBLEM_FILE_BYTES}, a problem file's limit)")
                match = _PROBLEM.fullmatch(member.name)
                if match is None:
                    raise DatasetError(f"{label}: unexpected member {member.name!r} (expected "
                                       "problems/<family>/<file>.yaml)")
                family = match[1].removesuffix(suffix)
                rel = PurePosixPath(folder.name, "problems", family, match[2])
                budget.copy(inner.extractfile(member), _path(folder.parent, rel), member.name, label,
                            MAX_PROBLEM_FILE_BYTES)
    except _CORRUPT as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(f"{label}: corrupt problem archive ({exc})") from None


def _path(staging: Path, rel: PurePosixPath) -> Path:
    """Where ``rel`` goes below ``staging`` (checked again after :func:`_relative`)."""
    path = staging.joinpath(*rel.parts)
    if staging.resolve() not in path.resolve().parents:
        raise DatasetError(f"refusing to write {rel} outside {staging}")
    return path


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
