"""The decorator CHOMP's compiled kernels are built with: numba's ``njit``, without fastmath
(every expression rounds as written), cached on disk where numba finds a writable place; and
the scalar helpers the kernels share (NaN-propagating min and max as numpy's, a sign).

numba keeps its cache next to the source (``__pycache__``), else in ``NUMBA_CACHE_DIR`` or the
user's cache folder; where none of them can be written, ``cache=True`` fails at import. The
kernels are then compiled in each process instead (a few seconds once per process), which
changes no value.
"""

from __future__ import annotations

import numba
import numpy as np


def compiled(func):
    """``numba.njit(cache=True)(func)``, or ``numba.njit(func)`` where nothing can be cached."""
    try:
        return numba.njit(cache=True)(func)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(func)


NAN = np.nan


@compiled
def nan_max(a, b):
    """np.maximum: NaN when either is NaN."""
    if np.isnan(a) or np.isnan(b):
        return NAN
    return max(a, b)


@compiled
def nan_min(a, b):
    """np.minimum: NaN when either is NaN."""
    if np.isnan(a) or np.isnan(b):
        return NAN
    return min(a, b)


@compiled
def sign(v):
    return 1.0 if v >= 0.0 else -1.0


__all__ = ["NAN", "compiled", "nan_max", "nan_min", "sign"]
