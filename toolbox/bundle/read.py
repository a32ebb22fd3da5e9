"""Reading the files of a saved model bundle as data: each read once, bounded, links refused.

A bundle may come from a stranger, so every file of it is opened by its plain name inside the
bundle folder with ``O_NOFOLLOW | O_NONBLOCK`` (a symlink, a FIFO or a device is refused, never
followed or waited on), checked to be a regular file on the descriptor itself (``fstat``) and
read up to a size cap. A ``.skops`` file is read into memory once; its checksum, its zip
structure and every member are checked on those bytes, and skops later builds the estimator
from the same bytes, so nothing can change between the check and the use.

:func:`inspect_skops` checks the zip from memory before skops opens it: the end record is the
last 22 bytes (no comment, no zip64 records, no data before the first member), at most
:data:`MAX_MEMBERS` members named ``schema.json`` or ``<digits>.npy`` (so no ``/``, ``..``
or absolute name), no duplicates, no encryption, stored or deflated only, and every member is
decompressed as a stream with its own and the running total's cap counted on the bytes that
come out (the sizes the headers claim are only a first refusal). An ``.npy`` member must hold
an array numpy loads with ``allow_pickle=False`` (no object fields), whose data is exactly as
long as its header says.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import stat
import struct
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

MAX_MANIFEST_BYTES = 4 << 20
"""Largest ``manifest.json`` (the committed reports' manifests are about 21 kB)."""
MAX_SKOPS_BYTES = 1 << 30
"""Largest ``.skops`` file: it is read into memory once (an extra-trees model of 200 trees per
slot on a few thousand environments is about 70 MB)."""
MAX_DATA_BYTES = 256 << 20
"""Largest data file a bundle carries (a seed library, a mesh)."""
MAX_MEMBERS = 20_000
"""Most members of a ``.skops`` zip (three arrays per tree of a forest, a few per other estimator)."""
MAX_SCHEMA_BYTES = 32 << 20
"""Largest decompressed ``schema.json`` of a ``.skops`` file (about 14 kB per tree of a forest)."""
MAX_UNPACKED_BYTES = 1 << 30
"""Largest total of the decompressed members of a ``.skops`` file."""
MAX_NPY_HEADER = 10_000
_CHUNK = 1 << 20
_END_RECORD = struct.Struct("<4s4H2LH")
_END_SIGNATURE, _ZIP64_LOCATOR = b"PK\x05\x06", b"PK\x06\x07"
_CENTRAL_ENTRY_BYTES = 46
_MEMBER_NAME = re.compile(r"(?:schema\.json|[0-9]{1,20}\.npy)\Z")
_PLAIN_KINDS = "biuf"
_FILE_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
               (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
               (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link"))
_OPEN_FLAGS = (os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
               | getattr(os, "O_CLOEXEC", 0))


class BundleError(ValueError):
    """A saved model bundle, or one of its files, that is refused; the message is one line
    naming the file and what is wrong with it."""


@dataclass(frozen=True)
class ArrayHeader:
    """What an ``.npy`` member of a ``.skops`` file holds: its shape, dtype, order and the
    SHA-256 of its data (two members are the same array when all four are equal)."""

    shape: tuple[int, ...]
    dtype: object
    fortran_order: bool
    digest: str


def safe_name(name: str) -> bool:
    """True for a plain file name: no folder part, no ``..``, no control characters."""
    return (bool(name) and len(name) <= 255 and name not in (".", "..") and "/" not in name
            and "\\" not in name and "\0" not in name and name.isprintable())


def _kind(mode: int) -> str:
    return next((name for test, name in _FILE_KINDS if test(mode)), "a special file")


def _open(folder: Path, name: str, what: str) -> int:
    """A descriptor of the regular file ``folder/name``; BundleError for anything else."""
    path = folder / name
    if not safe_name(name):
        raise BundleError(f"{folder}: the manifest names {what} {name[:80]!r}, which is not a plain "
                          "file name inside the bundle")
    try:
        fd = os.open(path, _OPEN_FLAGS)
    except FileNotFoundError:
        raise
    except OSError as exc:
        if os.path.islink(path):
            raise BundleError(f"{path}: is a symbolic link; a bundle's files must be regular files "
                              "inside it") from None
        raise BundleError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise BundleError(f"{path}: is {_kind(mode)}, not a regular file")
    return fd


def read_bytes(folder: Path, name: str, limit: int, what: str) -> bytes:
    """The bytes of the regular file ``folder/name`` (at most ``limit``), read once."""
    fd = _open(folder, name, what)
    with os.fdopen(fd, "rb") as handle:
        size = os.fstat(fd).st_size
        if size > limit:
            raise BundleError(f"{folder / name}: is {size} bytes, more than the {limit} a bundle's "
                              f"{what} may have")
        data, more = handle.read(size), handle.read(1)
    if more or len(data) != size:
        raise BundleError(f"{folder / name}: changed while it was read")
    return data


def file_sha256(folder: Path, name: str, limit: int, what: str) -> str:
    """SHA-256 of the regular file ``folder/name``, streamed; refused beyond ``limit`` bytes."""
    fd = _open(folder, name, what)
    digest, total = hashlib.sha256(), 0
    with os.fdopen(fd, "rb") as handle:
        if os.fstat(fd).st_size > limit:
            raise BundleError(f"{folder / name}: is {os.fstat(fd).st_size} bytes, more than the {limit} "
                              f"a bundle's {what} may have")
        for block in iter(lambda: handle.read(_CHUNK), b""):
            total += len(block)
            if total > limit:
                raise BundleError(f"{folder / name}: is more than the {limit} bytes a bundle's "
                                  f"{what} may have")
            digest.update(block)
    return digest.hexdigest()


def inspect_skops(data: bytes, where: Path) -> tuple[bytes, dict[str, ArrayHeader]]:
    """``schema.json`` of a ``.skops`` file's bytes and the header of each ``.npy`` member.

    Raises
    ------
    BundleError
        The bytes are no zip of skops' shape, or a member breaks a cap or holds no plain array.
    """
    _check_end_record(data, where)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
            _check_members(infos, where)
            schema, headers, total = b"", {}, 0
            for info in infos:
                with archive.open(info) as member:
                    if info.filename == "schema.json":
                        schema = _read_member(member, info.filename, MAX_SCHEMA_BYTES, where)
                        total += len(schema)
                    else:
                        header, size = _read_array(member, info.filename, MAX_UNPACKED_BYTES - total, where)
                        headers[info.filename] = header
                        total += size
                if total > MAX_UNPACKED_BYTES:
                    raise BundleError(f"{where}: unpacks to more than {MAX_UNPACKED_BYTES} bytes")
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError,
            RuntimeError, OSError, UnicodeDecodeError, struct.error, zlib.error) as exc:
        raise BundleError(f"{where}: not a skops file (corrupt zip: {exc})") from None
    return schema, headers


def _check_end_record(data: bytes, where: Path, what: str = "a skops file") -> None:
    """The zip's end record must be its last 22 bytes and describe a small central directory
    right before it, which is then the one zipfile reads too."""
    size = _END_RECORD.size
    if len(data) < size or data[-size:-size + 4] != _END_SIGNATURE:
        raise BundleError(f"{where}: not {what} (no zip end record at its end)")
    _, disk, first_disk, on_disk, entries, cd_size, cd_offset, comment = _END_RECORD.unpack(data[-size:])
    if len(data) >= size + 20 and data[-size - 20:-size - 16] == _ZIP64_LOCATOR:
        raise BundleError(f"{where}: not {what} (zip64 records; {what} is a plain zip)")
    if (disk, first_disk, comment) != (0, 0, 0) or on_disk != entries:
        raise BundleError(f"{where}: not {what} (a zip split over disks or with a comment)")
    if entries > MAX_MEMBERS or cd_size > entries * (_CENTRAL_ENTRY_BYTES + 64):
        raise BundleError(f"{where}: has {entries} zip members in a {cd_size}-byte directory; "
                          f"{what} of a bundle has at most {MAX_MEMBERS}")
    if cd_offset + cd_size != len(data) - size:
        raise BundleError(f"{where}: not {what} (data outside the zip's members)")


def _check_members(infos: list, where: Path, pattern: re.Pattern = _MEMBER_NAME,
                   what: str = "a skops file", holds: str = "schema.json and <number>.npy") -> None:
    names = [info.filename for info in infos]
    if len(names) > MAX_MEMBERS:
        raise BundleError(f"{where}: has {len(names)} zip members; {what} of a bundle has "
                          f"at most {MAX_MEMBERS}")
    for info in infos:
        if not pattern.match(info.filename):
            raise BundleError(f"{where}: holds a member named {info.filename[:80]!r}; {what} "
                              f"holds only {holds}")
        if info.flag_bits & 0x1 or info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise BundleError(f"{where}: member {info.filename} is encrypted or compressed other "
                              "than stored or deflated")
        cap = MAX_SCHEMA_BYTES if info.filename == "schema.json" else MAX_UNPACKED_BYTES
        if info.file_size > cap:
            raise BundleError(f"{where}: member {info.filename} unpacks to more than {cap} bytes")
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise BundleError(f"{where}: holds the member {twice[0]} more than once")
    if pattern is _MEMBER_NAME and "schema.json" not in names:
        raise BundleError(f"{where}: not a skops file (no schema.json)")
    if sum(info.file_size for info in infos) > MAX_UNPACKED_BYTES:
        raise BundleError(f"{where}: unpacks to more than {MAX_UNPACKED_BYTES} bytes")


def _read_member(member, name: str, limit: int, where: Path) -> bytes:
    """The decompressed bytes of a member, counted as they come out and refused beyond ``limit``."""
    parts, total = [], 0
    while block := member.read(_CHUNK):
        total += len(block)
        if total > limit:
            raise BundleError(f"{where}: member {name} unpacks to more than {limit} bytes")
        parts.append(block)
    return b"".join(parts)


def _read_array(member, name: str, limit: int, where: Path,
                cap: int = MAX_UNPACKED_BYTES) -> tuple[ArrayHeader, int]:
    """An ``.npy`` member's header, and its size, with its data streamed past and counted
    (``limit``: the bytes left of the file's ``cap`` on its decompressed members)."""
    import numpy as np

    try:
        version = np.lib.format.read_magic(member)
        if version not in ((1, 0), (2, 0)):
            raise ValueError(f"npy format version {version}")
        read = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
        shape, fortran, dtype = read[version](member, max_header_size=MAX_NPY_HEADER)
    except (ValueError, TypeError, SyntaxError) as exc:
        raise BundleError(f"{where}: member {name} is not an npy array ({exc})") from None
    if not isinstance(fortran, bool) or not _plain(dtype):
        raise BundleError(f"{where}: member {name} holds an array of dtype {dtype}; a bundle's arrays "
                          "are numbers (no objects, which would need pickle)")
    if any(extent < 0 for extent in shape):
        raise BundleError(f"{where}: member {name} has the shape {shape}")
    header_bytes, expected = member.tell(), dtype.itemsize
    for extent in shape:
        expected *= extent
    if header_bytes + expected > limit:
        raise BundleError(f"{where}: unpacks to more than {cap} bytes")
    counted, digest = 0, hashlib.sha256()
    while counted <= expected and (block := member.read(_CHUNK)):
        counted += len(block)
        digest.update(block)
    if counted != expected:
        raise BundleError(f"{where}: member {name} holds {counted} bytes of data where its header "
                          f"({dtype}, shape {shape}) says {expected}")
    return ArrayHeader(tuple(shape), dtype, fortran, digest.hexdigest()), header_bytes + counted


def _plain(dtype) -> bool:
    """Numbers, or a record of numbers and fixed-size arrays of numbers: what
    ``np.load(allow_pickle=False)`` loads as data."""
    if dtype.hasobject or dtype.subdtype is not None:
        return False
    if dtype.fields is None:
        return dtype.kind in _PLAIN_KINDS
    bases = [field[0].base for field in dtype.fields.values()]
    return all(base.fields is None and base.kind in _PLAIN_KINDS for base in bases)


def nested_deeper(value, limit: int) -> bool:
    """True when the parsed JSON ``value`` nests lists and objects more than ``limit`` deep."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if depth >= limit:
                return True
            stack.extend((child, depth + 1) for child in (item.values() if isinstance(item, dict) else item))
    return False
