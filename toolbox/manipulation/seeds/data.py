"""A seed library learned from data: complete-planner solutions of training problems,
clustered and expressed relative to each problem's start and goal.

The paper's seeds (a posture and an exploration point around the start-goal midpoint) cannot
thread narrow passages such as a cage's bars; paths that a complete planner found in *other*
scenes of the same distribution can. A solved training path ``P`` is read at ``n_knots``
fractions ``s`` of its joint-space arc length and stored as its residual from the straight
line, ``r(s) = P(s) - ((1 - s) q_start + s q_goal)``; k-means groups the residual vectors and
each cluster centre becomes one seed. In a new scene seed ``i`` runs start → the straight
line plus residual ``i`` at every knot → goal (clipped into the joint limits).

Only training environments are read (never test ones), from the evaluation store of a
finished run whose scenario offers the complete planner (``fallback.enabled``)::

    python -m toolbox.manipulation.library scenarios/mbm_panda_paper_seeds.yaml --run reports/mbm_panda_paper_seeds \\
        --out scenarios/libraries/mbm_panda_rrt30.json

A scenario then names the file in ``seeds.library_file``; its seeds are ``data_00`` ...
(largest cluster first). The file is JSON: inspectable, and its sha256 is part of the
evaluation key, so changing it never reuses stale evaluations.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

FORMAT = "toolbox seed library"
VERSION = 1
MAX_LIBRARY_BYTES = 16 << 20
"""Largest library file read (30 seeds of 5 knots for 7 joints take 20 KB)."""


def residuals(q_start: np.ndarray, q_goal: np.ndarray, path: np.ndarray,
              fractions: np.ndarray) -> np.ndarray:
    """The path's offsets from the straight start-goal line at arc-length ``fractions``."""
    path = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = fractions * cum[-1] if cum[-1] > 0 else np.zeros_like(fractions)
    points = np.stack([np.interp(s, cum, path[:, j]) for j in range(path.shape[1])], axis=1)
    line = (1.0 - fractions)[:, None] * q_start + fractions[:, None] * q_goal
    return points - line


def learn(problems: list[tuple[np.ndarray, np.ndarray, np.ndarray]], n_seeds: int,
          n_knots: int, random_state: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cluster the residuals of solved ``(q_start, q_goal, path)`` triples: the knots' fractions
    (n_knots,), the seeds' residuals (n_seeds, n_knots, n_joints), largest cluster first, and
    the cluster sizes."""
    from sklearn.cluster import KMeans

    if len(problems) < n_seeds:
        raise ValueError(f"{len(problems)} solved training problems cannot make {n_seeds} seeds")
    fractions = np.linspace(0.0, 1.0, n_knots + 2)[1:-1]
    R = np.array([residuals(a, b, p, fractions) for a, b, p in problems])
    flat = R.reshape(len(R), -1)
    km = KMeans(n_clusters=n_seeds, n_init=10, random_state=random_state).fit(flat)
    sizes = np.bincount(km.labels_, minlength=n_seeds)
    order = np.lexsort((np.arange(n_seeds), -sizes))  # largest first, ties by index
    centres = km.cluster_centers_[order].reshape(n_seeds, n_knots, -1)
    return fractions, centres, sizes[order]


def save(path: Path, fractions, centres, sizes, joint_names, source: dict) -> Path:
    from toolbox.files import atomic_write_text

    doc = {"format": FORMAT, "version": VERSION, "joint_names": list(joint_names),
           "knots": [float(s) for s in fractions], "cluster_sizes": [int(n) for n in sizes],
           "residuals_rad": np.round(centres, 9).tolist(), "source": source}
    return atomic_write_text(path, json.dumps(doc, indent=1) + "\n")


def read_library(path: str | Path) -> tuple[dict, bytes]:
    """A library file's document and bytes: a regular file of at most
    :data:`MAX_LIBRARY_BYTES`, JSON nested at most 64 levels, of this :data:`FORMAT` and
    :data:`VERSION`; else a ``ValueError`` naming the file."""
    from toolbox.safe_files import parse_json, read_bytes

    data = read_bytes(path, MAX_LIBRARY_BYTES, "seed library file")
    doc = parse_json(data, path, "seed library file")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise ValueError(f"{path}: not a {FORMAT!r} file of version {VERSION}")
    return doc, data


def load(path: str | Path, joint_names) -> tuple[np.ndarray, np.ndarray, str]:
    """The knots' fractions, the seeds' residuals and the file's sha256; ``ValueError`` (naming
    the file) when it is not a library for these joints."""
    path = Path(path)
    doc, data = read_library(path)
    try:
        fractions = np.asarray(doc["knots"], dtype=float)
        centres = np.asarray(doc["residuals_rad"], dtype=float)
        names = list(doc["joint_names"])
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: {error}") from None
    if names != list(joint_names):
        raise ValueError(f"{path}: made for joints {names}, the robot plans {list(joint_names)}")
    if centres.ndim != 3 or centres.shape[1:] != (len(fractions), len(names)) or not (
            np.all(np.isfinite(centres)) and np.all((fractions > 0) & (fractions < 1))):
        raise ValueError(f"{path}: residuals must be (seeds, {len(fractions)} knots, "
                         f"{len(names)} joints) finite numbers, knots inside (0, 1)")
    return fractions, centres, hashlib.sha256(data).hexdigest()

