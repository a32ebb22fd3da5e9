"""Reading a file someone else wrote: only regular files and folders, bounded in size and depth.

Every file the toolbox reads because a scenario, a model file or an archive names it goes
through these checks first, so that a FIFO, a device (``/dev/zero``), a 20 GB sparse file or a
JSON nested a million levels deep is one line instead of a hang, a ``MemoryError`` or a
``RecursionError``:

* :func:`check_regular_file` and :func:`read_bytes`: a regular file of at most ``limit``
  bytes (the kind is checked with ``stat`` before anything is opened, and again on the opened
  descriptor, which is opened with ``O_NONBLOCK`` so that even a FIFO swapped in between
  cannot block; at most ``limit + 1`` bytes are ever read);
* :func:`check_folder` and :func:`list_folder`: a folder (not a device or a FIFO), listed
  up to ``max_entries`` names;
* :func:`parse_json` and :func:`read_json`: JSON nested at most :data:`MAX_JSON_DEPTH`
  levels (measured on the text before ``json.loads`` builds anything);
* :func:`copy_at_most`: stream at most ``limit + 1`` bytes from one file object to another.

Problems raise :class:`FileProblem`, a ``ValueError`` whose text is one line
``PATH: what is wrong``; ``message`` holds the part after the path, for callers that locate
the problem themselves (``FILE:1:1: message``).
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any, BinaryIO

MAX_REFERENCED_FILE_BYTES = 256 << 20
"""Largest file a scenario may name (a map image, a mesh, a scene file, a library): 256 MiB."""
MAX_FOLDER_ENTRIES = 100_000
"""Most names listed from one folder."""
MAX_JSON_DEPTH = 64
"""Deepest nesting of lists and objects in a JSON file the toolbox reads."""
_CHUNK = 1 << 20

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISREG, "a regular file"))
_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)


class FileProblem(ValueError):
    """A file that cannot be read as asked: ``PATH: message``, one line.

    ``missing`` says the path does not exist; ``kind`` names what it is when it is the wrong
    kind of file (``"a FIFO"``, ``"a directory"``, ...), else None.
    """

    def __init__(self, path, message: str, *, missing: bool = False, kind: str | None = None) -> None:
        super().__init__(f"{path}: {message}")
        self.path, self.message, self.missing, self.kind = Path(path), message, missing, kind


def file_kind(mode: int) -> str:
    """What a ``st_mode`` is, as a phrase: ``"a FIFO"``, ``"a directory"``, ..."""
    return next((name for test, name in _KINDS if test(mode)), "a special file")


def size_text(limit: int) -> str:
    """``limit`` bytes for a message: ``1048576 bytes (1 MiB)``."""
    for shift, unit in ((30, "GiB"), (20, "MiB"), (10, "KiB")):
        if limit >= 1 << shift and limit % (1 << shift) == 0:
            return f"{limit} bytes ({limit >> shift} {unit})"
    return f"{limit} bytes"


def _stat(path, what: str) -> os.stat_result:
    try:
        return os.stat(path)
    except FileNotFoundError:
        raise FileProblem(path, f"{what} not found", missing=True) from None
    except (OSError, ValueError) as error:  # permissions, a symlink loop, a NUL in the name
        raise FileProblem(path, f"cannot read {what} ({getattr(error, 'strerror', None) or error})") from None


def _regular(path, status: os.stat_result, limit: int, what: str, hint: str) -> os.stat_result:
    if not stat.S_ISREG(status.st_mode):
        kind = file_kind(status.st_mode)
        raise FileProblem(path, f"cannot read {what}: it is {kind}, not a regular file", kind=kind)
    if status.st_size > limit:
        raise FileProblem(path, f"{what} is larger than {size_text(limit)}{hint}")
    return status


def check_regular_file(path, limit: int, what: str = "file", hint: str = "") -> os.stat_result:
    """The ``stat`` of ``path`` if it is a regular file of at most ``limit`` bytes (symlinks
    followed); else :class:`FileProblem`. ``hint`` is added to the too-large message."""
    return _regular(path, _stat(path, what), limit, what, hint)


def open_regular(path, limit: int, what: str = "file", hint: str = "") -> BinaryIO:
    """``path`` opened for binary reading once it is a regular file of at most ``limit``
    bytes (checked before opening and again on the descriptor); the caller closes it."""
    check_regular_file(path, limit, what, hint)
    try:
        handle = os.fdopen(os.open(path, _OPEN_FLAGS), "rb")
    except FileNotFoundError:
        raise FileProblem(path, f"{what} not found", missing=True) from None
    except (OSError, ValueError) as error:
        raise FileProblem(path, f"cannot read {what} ({getattr(error, 'strerror', None) or error})") from None
    try:
        _regular(path, os.fstat(handle.fileno()), limit, what, hint)  # the file opened, not the one stat saw
    except BaseException:
        handle.close()
        raise
    return handle


def read_bytes(path, limit: int, what: str = "file", hint: str = "") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; else :class:`FileProblem`."""
    with open_regular(path, limit, what, hint) as handle:
        try:
            data = handle.read(limit + 1)
        except OSError as error:  # an I/O error, EAGAIN from a file that is not what it said
            raise FileProblem(path, f"cannot read {what} ({error.strerror or error})") from None
    if len(data) > limit:  # it grew after the check
        raise FileProblem(path, f"{what} is larger than {size_text(limit)}{hint}")
    return data


def copy_at_most(source: BinaryIO, target: BinaryIO | None, limit: int, digest=None) -> int:
    """Copy ``source`` to ``target`` (None: read only) in chunks, at most ``limit + 1`` bytes;
    feed ``digest`` (a ``hashlib`` object) on the way. The number of bytes read: more than
    ``limit`` means the source held more and the copy stopped there."""
    done = 0
    while done <= limit:
        block = source.read(min(_CHUNK, limit + 1 - done))
        if not block:
            break
        done += len(block)
        if digest is not None:
            digest.update(block)
        if target is not None:
            target.write(block)
    return done


def check_folder(path, what: str = "folder") -> os.stat_result:
    """The ``stat`` of ``path`` if it is a folder (symlinks followed); else :class:`FileProblem`."""
    status = _stat(path, what)
    if not stat.S_ISDIR(status.st_mode):
        kind = file_kind(status.st_mode)
        raise FileProblem(path, f"{what} is {kind}, not a folder", kind=kind)
    return status


def list_folder(path, what: str = "folder", max_entries: int = MAX_FOLDER_ENTRIES) -> list[str]:
    """The sorted names in a folder of at most ``max_entries`` entries; else :class:`FileProblem`."""
    check_folder(path, what)
    names: list[str] = []
    try:
        with os.scandir(path) as entries:
            for entry in entries:
                if len(names) == max_entries:
                    raise FileProblem(path, f"{what} holds more than {max_entries} entries")
                names.append(entry.name)
    except OSError as error:
        raise FileProblem(path, f"cannot list {what} ({error.strerror or error})") from None
    return sorted(names)


# --- JSON -------------------------------------------------------------------------------------
_JSON_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.S)
_BRACKETS = b"[]{}"
_NOT_BRACKETS = bytes(b for b in range(256) if b not in _BRACKETS)
_STEPS = bytes.maketrans(_BRACKETS, bytes([1, 255, 1, 255]))  # opening +1, closing -1 (int8)


def json_depth(data: bytes) -> int:
    """The deepest nesting of lists and objects in JSON text (brackets inside strings do not
    count); exact for valid JSON, never less than what ``json.loads`` would recurse into."""
    import numpy as np

    brackets = _JSON_STRING.sub(b'""', data).translate(None, _NOT_BRACKETS)
    if not brackets:
        return 0
    steps = np.frombuffer(brackets.translate(_STEPS), dtype=np.int8)
    return int(np.cumsum(steps, dtype=np.int64).max())


def parse_json(data: bytes, path, what: str = "JSON file", max_depth: int = MAX_JSON_DEPTH) -> Any:
    """The value of JSON text ``data`` read from ``path``: UTF-8, nested at most ``max_depth``
    levels; else :class:`FileProblem` naming the line and column."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise FileProblem(path, f"{what} is not UTF-8 text (byte {error.start})") from None
    depth = json_depth(data)
    if depth > max_depth:
        raise FileProblem(path, f"{what} is nested {depth} levels deep (at most {max_depth})")
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise FileProblem(path, f"{what} is not JSON: {error.msg} (line {error.lineno}, column "
                                f"{error.colno})") from None
    except (ValueError, RecursionError) as error:  # e.g. an integer of too many digits
        raise FileProblem(path, f"{what} is not JSON the toolbox reads: {error}") from None


def read_json(path, limit: int, what: str = "JSON file", max_depth: int = MAX_JSON_DEPTH) -> Any:
    """:func:`parse_json` of a regular file of at most ``limit`` bytes."""
    return parse_json(read_bytes(path, limit, what), path, what, max_depth)


__all__ = ["FileProblem", "MAX_FOLDER_ENTRIES", "MAX_JSON_DEPTH", "MAX_REFERENCED_FILE_BYTES",
           "check_folder", "check_regular_file", "copy_at_most", "file_kind", "json_depth",
           "list_folder", "open_regular", "parse_json", "read_bytes", "read_json", "size_text"]
