"""One post-processing stage for every certified trajectory, whatever planner produced it.

1. **Certified shortcutting** (after OMPL's ``shortcutPath``): two random points on the path
   (uniform in the execution-time proxy's arc length) are joined by a straight edge when that
   saves time and :meth:`~toolbox.manipulation.judge.certify.Certifier.prove_edge` proves the edge
   free. The random stream is seeded per environment and action (:func:`stream_seed`), never
   per process, so a rerun anywhere gives the same path. The parts of the old edges that stay
   are sub-segments of proven edges.
2. **Time parameterization** with Drake's TOPPRA under the arm's velocity limits (from the
   plant) and acceleration limits (the plant's where finite, else the configured default).
   A piecewise-straight path cannot be followed at speed through a corner, so each interior
   vertex gets a quadratic blend that stays within a box of half-widths ``λ·w`` around the
   vertex, ``w`` the larger of the two unit directions' joint components: one clearance query
   proves that box free (:meth:`~toolbox.manipulation.judge.certify.Certifier.ball_radius`), so the
   blended C¹ path that TOPPRA times is certified too. Where no blend can be proven the arm
   stops at the vertex.

The cost stays the paper's proxy (execution time at ``max_speed_rad_s`` per joint) of the
post-processed path; TOPPRA's durations are recorded beside it.
"""

from __future__ import annotations

import contextlib
import logging
import zlib
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.optimization import CalcGridPointsOptions, Toppra
from pydrake.trajectories import PiecewisePolynomial

from toolbox.manipulation.judge.certify import Certifier
from toolbox.manipulation.judge.collision import execution_time_s
from toolbox.manipulation.judge.config import PostprocessConfig

#: a blend shorter than this (rad) is no blend: the arm stops at the vertex
MIN_BLEND_RAD = 1e-6


def stream_seed(random_seed: int, scene_key: str, action_id: str) -> np.random.SeedSequence:
    """The random stream of one (environment, action): from names, never from the process."""
    return np.random.SeedSequence(
        [random_seed, zlib.crc32(scene_key.encode()), zlib.crc32(action_id.encode())])


def _dedupe(path: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.abs(np.diff(path, axis=0)).max(axis=1) > 0.0])
    out = path[keep]
    if not np.array_equal(out[-1], path[-1]):
        out = np.vstack([out, path[-1]])
    return out


def _snap(s: float, cum: np.ndarray, within: float) -> float:
    k = int(np.argmin(np.abs(cum - s)))
    return float(cum[k]) if abs(cum[k] - s) <= within else s


def shortcut(certifier: Certifier, path: np.ndarray, rng: np.random.Generator,
             config: PostprocessConfig) -> tuple[np.ndarray, int]:
    """Certified random shortcuts; returns the new path and how many were taken."""
    path = _dedupe(np.asarray(path, dtype=float))
    taken = 0
    spent = certifier.queries
    for _ in range(config.shortcut_attempts):
        if len(path) < 3 or certifier.queries - spent >= config.shortcut_max_queries:
            break
        seg = np.abs(np.diff(path, axis=0)).max(axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        s1, s2 = np.sort(rng.uniform(0.0, cum[-1], 2))
        # a point near a vertex becomes the vertex: no sliver edges for TOPPRA to choke on
        s1, s2 = (_snap(x, cum, config.shortcut_snap_rad) for x in (s1, s2))
        i = min(int(np.searchsorted(cum, s1, side="right")) - 1, len(seg) - 1)
        j = min(int(np.searchsorted(cum, s2, side="right")) - 1, len(seg) - 1)
        if i == j:
            continue
        p1 = path[i] + (s1 - cum[i]) / seg[i] * (path[i + 1] - path[i])
        p2 = path[j] + (s2 - cum[j]) / seg[j] * (path[j + 1] - path[j])
        if (s2 - s1) - np.abs(p2 - p1).max() < config.shortcut_min_gain_rad:
            continue
        budget = min(config.shortcut_edge_queries,
                     config.shortcut_max_queries - (certifier.queries - spent))
        if certifier.prove_edge(p1, p2, budget=budget).proven:
            path = _dedupe(np.vstack([path[:i + 1], p1, p2, path[j + 1:]]))
            taken += 1
    return path, taken


def blended_path(certifier: Certifier, path: np.ndarray,
                 config: PostprocessConfig
                 ) -> tuple[PiecewisePolynomial, np.ndarray, np.ndarray] | None:
    """The C¹ path TOPPRA times: straight pieces joined by proven quadratic corner blends.

    Parameterized by Euclidean joint-space length (unit speed on the straight pieces). A
    cubic Hermite piece reproduces both a straight piece (equal tangents along it) and a
    quadratic blend (tangents ``2(v − p_in)``, ``2(p_out − v)`` per unit of its parameter); a
    vertex without a provable blend gets a zero tangent, which keeps the neighbouring pieces on
    their edges (the Hermite weight along the edge is then monotone). Returns the path, the
    parameters that must be grid points (blend middles: a blend's curvature is constant, so
    one point sees it) and those of the stops (never grid points: the path's tangent vanishes
    there, which leaves TOPPRA's path acceleration unconstrained); None for a path that does
    not move.
    """
    V = _dedupe(np.asarray(path, dtype=float))
    n = len(V)
    if n < 2:
        return None
    d = np.diff(V, axis=0)
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    knots, tangents, sizes, marks, stops = [V[0]], [u[0]], [], [], []
    for i in range(1, n - 1):
        cap = config.blend_fraction * min(length[i - 1], length[i])
        w = np.maximum(np.abs(u[i - 1]), np.abs(u[i]))
        straight = np.abs(u[i] - u[i - 1]).max() < 1e-12  # no corner: nothing to prove
        lam = cap if straight else certifier.ball_radius(V[i], w, cap)
        if lam < MIN_BLEND_RAD:
            knots.append(V[i]), tangents.append(np.zeros(V.shape[1]))
            sizes.append(None)
            stops.append(len(knots) - 1)
            continue
        knots += [V[i] - lam * u[i - 1], V[i] + lam * u[i]]
        tangents += [u[i - 1], u[i]]
        sizes += [None, 2 * lam]  # the piece before the blend is straight; the blend is 2λ long
    knots.append(V[-1]), tangents.append(u[-1]), sizes.append(None)
    K = np.array(knots)
    breaks = [0.0]
    for k, size in enumerate(sizes):
        step = size if size is not None else float(np.linalg.norm(K[k + 1] - K[k]))
        if size is not None:
            marks.append(breaks[-1] + 0.5 * step)
        breaks.append(breaks[-1] + max(step, 1e-12))
    pp = PiecewisePolynomial.CubicHermite(np.array(breaks), K.T, np.array(tangents).T)
    return pp, np.unique(np.array(marks)), np.array([breaks[k] for k in stops])


@contextlib.contextmanager
def _quiet_drake():
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        drake_log.setLevel(level)


def acceleration_limits(plant, default_rad_s2: float) -> np.ndarray:
    """The plant's acceleration limits where finite, else the configured default."""
    a = np.asarray(plant.GetAccelerationUpperLimits(), dtype=float)
    return np.where(np.isfinite(a) & (a > 0), a, default_rad_s2)


def toppra_duration(certifier: Certifier, path: np.ndarray,
                    config: PostprocessConfig) -> float:
    """Time-optimal duration of the blended path under the arm's limits (NaN if TOPPRA fails)."""
    built = blended_path(certifier, path, config)
    if built is None:
        return 0.0
    pp, marks, stops = built
    plant = certifier.model.plant
    options = CalcGridPointsOptions(max_err=config.toppra_max_err_rad,
                                    max_iter=100, max_seg_length=config.toppra_max_seg_rad,
                                    min_points=config.toppra_min_points)
    base = np.asarray(Toppra.CalcGridPoints(pp, options)).ravel()
    v = np.asarray(plant.GetVelocityUpperLimits(), dtype=float)
    a = acceleration_limits(plant, config.acceleration_limit_rad_s2)
    for extra in (marks, marks[::2], np.zeros(0)):  # fewer forced points if TOPPRA fails
        grid = np.unique(np.concatenate([base, extra]))
        grid = grid[np.concatenate([[True], np.diff(grid) > 1e-7])]
        if stops.size:
            grid = grid[np.min(np.abs(grid[:, None] - stops[None, :]), axis=1) > 1e-6]
        grid[0], grid[-1] = pp.start_time(), pp.end_time()
        toppra = Toppra(pp, plant, grid)
        toppra.AddJointVelocityLimit(-v, v)
        toppra.AddJointAccelerationLimit(-a, a)
        with _quiet_drake():  # a failure here is data (NaN), not an error to log
            result = toppra.SolvePathParameterization()
        if result is not None:
            return float(result.end_time())
    return float("nan")


@dataclass(frozen=True)
class Postprocessed:
    trajectory: np.ndarray  # the shortcut path's vertices
    shortcuts: int
    proxy_s: float
    proxy_raw_s: float
    toppra_s: float
    toppra_raw_s: float
    queries: int

    def arrays(self) -> dict[str, np.ndarray]:
        return {"toppra_s": np.array([self.toppra_s]), "toppra_raw_s": np.array([self.toppra_raw_s]),
                "proxy_raw_s": np.array([self.proxy_raw_s])}


def postprocess(certifier: Certifier, raw: np.ndarray, seed: np.random.SeedSequence,
                config: PostprocessConfig, max_speed_rad_s: float,
                time_raw: bool = True) -> Postprocessed:
    """Shortcut a certified trajectory and time both it and (``time_raw``) the raw one; the
    raw path's timing is a measure for reports and changes nothing else."""
    start = certifier.queries
    rng = np.random.default_rng(seed)
    path, taken = shortcut(certifier, raw, rng, config) if config.shortcut else (_dedupe(raw), 0)
    toppra_raw = (toppra_duration(certifier, raw, config) if config.toppra and time_raw
                  else float("nan"))
    toppra = toppra_duration(certifier, path, config) if config.toppra else float("nan")
    return Postprocessed(path, taken, execution_time_s(path, max_speed_rad_s),
                         execution_time_s(raw, max_speed_rad_s), toppra, toppra_raw,
                         certifier.queries - start)
