"""The decorator CHOMP's compiled kernels are built with: numba's ``njit``, without fastmath
(every expression rounds as written), cached on disk where numba finds a writable place.

numba keeps its cache next to the source (``__pycache__``), else in ``NUMBA_CACHE_DIR`` or the
user's cache folder; where none of them can be written, ``cache=True`` fails at import. The
kernels are then compiled in each process instead (a few seconds once per process), which
changes no value.
"""

from __future__ import annotations

import numba


def compiled(func):
    """``numba.njit(cache=True)(func)``, or ``numba.njit(func)`` where nothing can be cached."""
    try:
        return numba.njit(cache=True)(func)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(func)


__all__ = ["compiled"]
