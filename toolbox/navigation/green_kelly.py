"""Green–Kelly maximum-discrepancy ordering of a path library (Green and Kelly 2006).

Greedy max–min dispersion: start from the medoid path (least total distance to the others,
the straight path in a symmetric library), then repeatedly take the path whose distance to the
nearest already-chosen path is largest. The distance between two paths is the mean pointwise
distance between their samples at equal arc length (proportional to the area swept between
them). The baseline uses the first N of this order, the same list in every state.
"""

from __future__ import annotations

import numpy as np


def path_distance_matrix(points_m: np.ndarray, chunk: int = 64) -> np.ndarray:
    """(P, P) mean pointwise distance between paths given as (P, S, 2) samples."""
    n = points_m.shape[0]
    distances = np.empty((n, n), dtype=np.float64)
    for start in range(0, n, chunk):
        block = points_m[start:start + chunk, None] - points_m[None]
        distances[start:start + chunk] = np.sqrt(np.einsum("ijsk,ijsk->ijs", block, block)).mean(-1)
    return distances


def green_kelly_order(points_m: np.ndarray) -> np.ndarray:
    """Indices of all paths in Green–Kelly order (ties go to the lower index)."""
    distances = path_distance_matrix(points_m)
    n = distances.shape[0]
    first = int(np.argmin(distances.sum(axis=1)))
    order = [first]
    nearest = distances[first].copy()
    chosen = np.zeros(n, dtype=bool)
    chosen[first] = True
    for _ in range(n - 1):
        candidate = np.where(chosen, -np.inf, nearest)
        nxt = int(np.argmax(candidate))
        order.append(nxt)
        chosen[nxt] = True
        np.minimum(nearest, distances[nxt], out=nearest)
    return np.asarray(order, dtype=np.intp)
