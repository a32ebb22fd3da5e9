"""The bounds of the navigation domain's scenario values, and the bounded types that carry them.

Lengths are in metres, each positive and at most :data:`MAX_SITE_M`; what they cost depends
on how many map cells they span, so the configs also check them against the cell size (a
filter's scale, a path's length, a region's size), with the limits here. Each constant says
what a 24 GB, 2-core machine can hold or finish.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

MAX_SITE_M = 1_000_000.0
"""Largest length on a site, in metres (1000 km: a 4096-cell map of 100 m cells is 410 km)."""
MAX_CELL_M = 100.0
"""Largest side of one map cell, in metres."""
MAX_MAP_CELLS = 1 << 30
"""Most cells of all of a run's maps together (about 64 maps of 4096 x 4096, 16000 of
256 x 256): each map is generated, filtered into texton features and searched for paths."""
MAX_SIGMA_CELLS = 256.0
"""Largest Gaussian filter scale (the standard deviation of a noise field or a texton filter),
in cells: a filter takes 8 sigma + 1 taps per cell and axis (2 x 2049 at 256 cells)."""
MAX_REGION_SITES_CELLS = 250_000_000
"""Most (map cells x region sites) of a map's regimes: each cell measures its distance to
every site (2 GB of float64)."""
Metres = Annotated[float, Field(gt=0.0, le=MAX_SITE_M)]
"""A positive length on the site, in metres (at most :data:`MAX_SITE_M`)."""
CellSize = Annotated[float, Field(gt=0.0, le=MAX_CELL_M)]
MAX_SPAN_CELLS = 1024
"""Most cells a library path, a feature patch or a range band spans: per-path and per-patch
arrays grow with it (the default path spans 20 cells, the patch 20)."""
Distance = Annotated[float, Field(ge=0.0, le=MAX_SITE_M)]
"""A length on the site that may be 0, in metres."""


__all__ = ["MAX_CELL_M", "MAX_MAP_CELLS", "MAX_REGION_SITES_CELLS", "MAX_SIGMA_CELLS",
           "MAX_SITE_M", "MAX_SPAN_CELLS", "CellSize", "Distance", "Metres"]
