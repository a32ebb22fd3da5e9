"""How a result is judged, as scenario data: the certificate of success
(``certification``) and the one post-processing stage every trajectory goes through
(``postprocess``)."""

from __future__ import annotations

from pydantic import Field

from toolbox.manipulation.bounds import MAX_QUERIES, MAX_SCENE_M
from toolbox.scenario.schema import StrictModel


class CertificationConfig(StrictModel):
    """How success is proven (``certify.py``): every edge of a final trajectory is covered by
    clearance balls from the checker's signed distances and the arm's motion bound."""

    margin_m: float = Field(default=1e-4, gt=0.0, le=MAX_SCENE_M)
    """Distance every robot body keeps from everything (and from itself) on a certified edge:
    a safety margin for the distance query's numerical error."""
    min_step_rad: float = Field(default=1e-4, gt=0.0, le=1000.0)
    """Shortest sub-edge (largest joint change) the proof splits to; an edge with a part that
    cannot be covered at this step is not certified (it passes closer than about
    ``margin_m`` + motion bound x ``min_step_rad``)."""
    max_influence_m: float = Field(default=0.3, gt=0.0, le=MAX_SCENE_M)
    """Largest distance asked of the checker per query (more reports more pairs, slower)."""
    max_queries: int = Field(default=20000, ge=1, le=MAX_QUERIES)
    """Distance queries one trajectory's certificate may use; beyond: not certified. At most 1e7."""
    limit_tolerance_rad: float = Field(default=1e-6, ge=0.0, le=1000.0)
    """Joint-limit tolerance at the waypoints."""


class PostprocessConfig(StrictModel):
    """The one post-processing stage of every certified trajectory (``postprocess.py``):
    certified shortcuts, then TOPPRA timing (recorded; the cost stays the 1 rad/s proxy)."""

    shortcut: bool = Field(default=True, description="Apply certified random shortcuts; false keeps the raw path (repeated points removed).")
    shortcut_attempts: int = Field(default=30, ge=0, le=100_000)
    """Random shortcut attempts per trajectory (a fixed count: no clock involved); at most 1e5."""
    shortcut_min_gain_rad: float = Field(default=1e-3, ge=0.0, le=1000.0)
    """A shortcut is tried only if it saves at least this much proxy length (rad)."""
    shortcut_snap_rad: float = Field(default=0.01, ge=0.0, le=1000.0)
    """A shortcut end this close (proxy length, rad) to a vertex starts at the vertex."""
    shortcut_edge_queries: int = Field(default=60, ge=1, le=MAX_QUERIES)
    """Distance queries one shortcut edge may use before it is given up."""
    shortcut_max_queries: int = Field(default=1000, ge=1, le=MAX_QUERIES)
    """Distance queries all shortcuts of one trajectory may use; at most 1e7."""
    toppra: bool = True
    """Time both the raw and the post-processed path with TOPPRA."""
    acceleration_limit_rad_s2: float = Field(default=10.0, gt=0.0, le=1e6)
    """Joint acceleration limit where the robot model has none (the arm's URDF has none)."""
    blend_fraction: float = Field(default=0.45, gt=0.0, lt=0.5)
    """Largest corner blend as a fraction of the shorter neighbouring edge."""
    toppra_max_err_rad: float = Field(default=0.01, ge=1e-6, le=1000.0)
    """TOPPRA grid (``CalcGridPoints``): largest interpolation error. With the two below and a
    point in every blend's middle, durations came out 2–9% longer than on a 2000-point grid.
    At least 1e-6 (the grid doubles until it is met: a smaller error grows it past memory)."""
    toppra_max_seg_rad: float = Field(default=0.5, ge=1e-3, le=1000.0)
    """TOPPRA grid: largest gap between grid points (path parameter, rad); at least 1e-3 (a
    1000-point grid per radian of path)."""
    toppra_min_points: int = Field(default=8, ge=2, le=100_000)
    """TOPPRA grid: fewest grid points; at most 1e5."""


