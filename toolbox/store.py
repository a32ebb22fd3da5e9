"""SQLite store of evaluations, keyed so that a rerun resumes.

One row per (evaluation key, split, environment index): the outcomes of every action
evaluated on that environment (cost, success, compute time, status), the environment's
features, and any arrays a report may replay (trajectories, float32). The evaluation key is
a hash of everything that determines an evaluation (:meth:`Domain.evaluation_key` and the
scenario's ``random_seed``); a learner parameter is not part of it, so changing one
re-evaluates nothing, while changing the clutter changes the key and re-evaluates all.

The database runs in WAL mode and every environment is committed in its own transaction:
``kill -9`` mid-run loses at most the environments in flight, and a rerun computes only
those. A row is written only once its environment is complete.

One run at a time writes an output folder: :class:`RunLock` holds an exclusive lock on
``DIR/store.sqlite.lock`` for the run; a second run stops at once with :class:`StoreLocked`.
"""

from __future__ import annotations

import errno
import fcntl
import io
import json
import os
import sqlite3
import stat
import threading
import time
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SCHEMA_VERSION = 1
FEATURE_DTYPE = np.float32
"""Precision of stored features and arrays: the rover's 961 paths x 27 features halve."""


def as_stored(values: np.ndarray | None) -> np.ndarray | None:
    """Features as a stored record returns them: float32 precision, float64 type."""
    return None if values is None else np.asarray(values, dtype=FEATURE_DTYPE).astype(float)


@dataclass(frozen=True)
class EnvironmentRecord:
    """Everything computed for one environment, as plain data (picklable).

    ``action_ids`` lists the evaluated actions (library ids, then reference ids); the
    arrays ``cost``, ``success``, ``time_s`` and ``status`` follow that order. ``X``/``F``
    are the domain's features (``None`` when it has none). ``arrays[action_id][name]`` holds
    replayable arrays, ``info`` JSON-able facts about the environment (e.g. its seed).
    """

    split: str
    index: int
    action_ids: tuple[str, ...]
    cost: np.ndarray
    success: np.ndarray
    time_s: np.ndarray
    status: tuple[str, ...]
    X: np.ndarray | None = None
    F: np.ndarray | None = None
    arrays: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)
    info: Mapping = field(default_factory=dict)
    wall_s: float = 0.0


def _pack(arrays: Mapping[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
    return buffer.getvalue()


def _unpack(blob: bytes | None, keep=None) -> dict[str, np.ndarray]:
    """The arrays of ``blob`` (only the names ``keep`` accepts, when given: npz members are
    read one by one, so the others are never decompressed)."""
    if not blob:
        return {}
    with np.load(io.BytesIO(blob), allow_pickle=False) as data:
        return {k: data[k] for k in data.files if keep is None or keep(k)}


class Store:
    """Evaluation store in one SQLite file (created on first use)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=60.0)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute(
            """CREATE TABLE IF NOT EXISTS environments (
                   key TEXT NOT NULL, split TEXT NOT NULL, env INTEGER NOT NULL,
                   action_ids TEXT NOT NULL, status TEXT NOT NULL, info TEXT NOT NULL,
                   outcomes BLOB NOT NULL, features BLOB, arrays BLOB,
                   wall_s REAL NOT NULL, created REAL NOT NULL,
                   PRIMARY KEY (key, split, env))"""
        )
        self._db.execute("CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT)")
        self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
        self._db.commit()

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def put(self, key: str, record: EnvironmentRecord) -> None:
        """Write one complete environment in its own transaction."""
        outcomes = _pack({"cost": record.cost, "success": record.success, "time_s": record.time_s})
        features = {k: np.asarray(v, dtype=FEATURE_DTYPE) for k, v in (("X", record.X), ("F", record.F))
                    if v is not None}
        flat = {f"{a}\x1f{name}": np.asarray(v, dtype=FEATURE_DTYPE)
                for a, arrays in record.arrays.items() for name, v in arrays.items()}
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO environments VALUES (?,?,?,?,?,?,?,?,?,?,?)",
                (key, record.split, record.index, json.dumps(list(record.action_ids)),
                 json.dumps(list(record.status)), json.dumps(dict(record.info)), outcomes,
                 _pack(features) if features else None, _pack(flat) if flat else None,
                 float(record.wall_s), time.time()),
            )

    def have(self, key: str, split: str, action_ids: Iterable[str]) -> set[int]:
        """Indices of ``split`` already stored with (at least) all of ``action_ids``."""
        wanted = set(action_ids)
        rows = self._db.execute(
            "SELECT env, action_ids FROM environments WHERE key=? AND split=?", (key, split)
        )
        return {env for env, ids in rows if wanted <= set(json.loads(ids))}

    def get(self, key: str, split: str, index: int, with_arrays: bool = False,
            array_names: Collection[str] = ()) -> EnvironmentRecord:
        """One stored environment; its arrays with ``with_arrays``, or only the arrays named
        ``array_names`` (of every action: small scalars such as a secondary measure)."""
        names = set(array_names)
        keep = None if with_arrays or not names else (lambda flat: flat.split("\x1f", 1)[1] in names)
        with_arrays = with_arrays or bool(names)
        row = self._db.execute(
            "SELECT action_ids, status, info, outcomes, features, wall_s"
            + (", arrays" if with_arrays else "")
            + " FROM environments WHERE key=? AND split=? AND env=?",
            (key, split, index),
        ).fetchone()
        if row is None:
            raise KeyError(f"no stored evaluation for {split} environment {index}")
        outcomes, features = _unpack(row[3]), _unpack(row[4])
        arrays: dict[str, dict[str, np.ndarray]] = {}
        if with_arrays:
            for flat_name, value in _unpack(row[6], keep).items():
                action, name = flat_name.split("\x1f", 1)
                arrays.setdefault(action, {})[name] = value
        return EnvironmentRecord(
            split=split, index=index, action_ids=tuple(json.loads(row[0])),
            cost=outcomes["cost"], success=outcomes["success"].astype(bool),
            time_s=outcomes["time_s"], status=tuple(json.loads(row[1])),
            X=None if "X" not in features else features["X"].astype(float),
            F=None if "F" not in features else features["F"].astype(float), arrays=arrays,
            info=json.loads(row[2]), wall_s=row[5],
        )

    def count(self, key: str | None = None) -> int:
        if key is None:
            return self._db.execute("SELECT COUNT(*) FROM environments").fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM environments WHERE key=?", (key,)).fetchone()[0]


LOCK_NAME = "store.sqlite.lock"


class StoreLocked(RuntimeError):
    """Another run is writing the same output folder."""


class RunLock:
    """The right of one run to write an output folder, for as long as the ``with`` block lasts.

    An ``flock`` on ``DIR/store.sqlite.lock``, which holds the pid of the run that has it. The
    kernel drops the lock when that process ends, however it ends (``kill -9`` included), so
    a stale file never blocks a later run. A second process gets :class:`StoreLocked` at
    once; within one process the lock is re-entrant (a run may take it at several levels).
    """

    _held: dict[str, list[int]] = {}  # real path of the lock file -> [descriptor, depth]
    _guard = threading.Lock()

    def __init__(self, out_dir: str | Path):
        self.out_dir = Path(out_dir)
        self.path = self.out_dir / LOCK_NAME

    def __enter__(self) -> "RunLock":
        self.out_dir.mkdir(parents=True, exist_ok=True)
        key = os.path.realpath(self.path)
        with self._guard:
            held = self._held.get(key)
            if held is not None:
                held[1] += 1
                return self
            if os.path.islink(self.path):  # the pid is written into the lock: never elsewhere
                raise OSError(errno.ELOOP, "the lock file is a symbolic link", str(self.path))
            fd = os.open(key, os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | os.O_CLOEXEC, 0o644)
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                os.close(fd)
                raise OSError(errno.EINVAL, "the lock file is not a regular file", str(self.path))
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise StoreLocked(f"{self.out_dir}: another run (pid {holder}) is writing this "
                                  "folder; wait for it to end or use another output folder") from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            self._held[key] = [fd, 1]
        return self

    def __exit__(self, *exc) -> None:
        key = os.path.realpath(self.path)
        with self._guard:
            held = self._held[key]
            held[1] -= 1
            if held[1] == 0:
                del self._held[key]
                os.ftruncate(held[0], 0)
                os.close(held[0])  # closing the last descriptor releases the lock
