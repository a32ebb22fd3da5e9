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
   stops at the vertex, and the path is timed part by part between such stops. The
   rest-to-rest timing of each part along its vertices (stopping at every corner, exact and
   always feasible) bounds what is reported: TOPPRA's duration where it is below it, else the
   bound, counted in the outcome.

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

from toolbox.manipulation.judge import timing
from toolbox.manipulation.judge.certify import Certifier
from toolbox.manipulation.judge.collision import execution_time_s
from toolbox.manipulation.judge.config import PostprocessConfig

#: a blend shorter than this (rad) is no blend: the arm stops at the vertex
MIN_BLEND_RAD = 1e-6
#: two edge directions closer than this (∞-norm) meet at no corner (as in the rest-to-rest timing)
COLLINEAR_TOL = timing.COLLINEAR_TOL
#: a TOPPRA grid point this close (path parameter, rad) to a blend's middle or an end is left out
GRID_GAP = 1e-7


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


@dataclass(frozen=True)
class BlendedPart:
    """One rest-to-rest part of the blended path: from an end of the path or a stop to the next.

    ``vertices`` are the certified path's vertices it runs along; ``path`` is the C¹ curve TOPPRA
    times (None for a part without a corner: one straight motion, timed in closed form) and
    ``grid`` the parameters its grid must hold (blend middles: a blend's curvature is constant,
    so one point sees it)."""

    vertices: np.ndarray
    path: PiecewisePolynomial | None
    grid: np.ndarray


def _part(V: np.ndarray, u: np.ndarray, first: int, last: int,
          blends: list[tuple[int, float]], corner: bool) -> BlendedPart:
    """The part from vertex ``first`` to ``last`` (both at rest) through its blends
    ``(vertex, λ)``: straight pieces at unit speed and quadratic blends, as one cubic Hermite
    (none without a ``corner``: a blend through a collinear vertex is straight too)."""
    vertices = V[first:last + 1]
    if not corner:
        return BlendedPart(vertices, None, np.zeros(0))
    knots, tangents, sizes = [V[first]], [u[first]], []
    for i, lam in blends:
        knots += [V[i] - lam * u[i - 1], V[i] + lam * u[i]]
        tangents += [u[i - 1], u[i]]
        sizes += [None, 2 * lam]  # the piece before the blend is straight; the blend is 2λ long
    knots.append(V[last]), tangents.append(u[last - 1]), sizes.append(None)
    K = np.array(knots)
    breaks, grid = [0.0], []
    for k, size in enumerate(sizes):
        step = size if size is not None else float(np.linalg.norm(K[k + 1] - K[k]))
        if size is not None:
            grid.append(breaks[-1] + 0.5 * step)
        breaks.append(breaks[-1] + max(step, 1e-12))
    pp = PiecewisePolynomial.CubicHermite(np.array(breaks), K.T, np.array(tangents).T)
    return BlendedPart(vertices, pp, np.array(grid))


def blended_path(certifier: Certifier, path: np.ndarray,
                 config: PostprocessConfig) -> list[BlendedPart]:
    """The path TOPPRA times, as rest-to-rest parts: straight pieces joined by proven quadratic
    corner blends, split where the arm stops (a corner without a provable blend).

    Each part is parameterized by Euclidean joint-space length, at unit speed on its straight
    pieces: the arm's rest at a stop is the rest at the ends of two parts, not a point of zero
    path speed inside one, which TOPPRA's discretization (constant path acceleration between
    grid points) cannot cross: a grid interval over such a point makes it brake to a crawl
    (1e5–5e6 s over two edges of a tenth of a radian). A cubic Hermite piece reproduces both
    a straight piece (equal tangents along it) and a quadratic blend (tangents ``2(v − p_in)``,
    ``2(p_out − v)`` per unit of its parameter). A collinear vertex is blended too (a straight
    blend, whose middle is a grid point like every blend's) but never a stop. An empty list
    for a path that does not move.
    """
    V = _dedupe(np.asarray(path, dtype=float))
    if len(V) < 2:
        return []
    d = np.diff(V, axis=0)
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    parts, first, blends, corner = [], 0, [], False
    for i in range(1, len(V) - 1):
        cap = config.blend_fraction * min(length[i - 1], length[i])
        w = np.maximum(np.abs(u[i - 1]), np.abs(u[i]))
        straight = np.abs(u[i] - u[i - 1]).max() < COLLINEAR_TOL  # no corner: nothing to prove
        lam = cap if straight else certifier.ball_radius(V[i], w, cap)
        if lam >= MIN_BLEND_RAD:
            blends.append((i, lam))
            corner = corner or not straight
        elif not straight:  # the arm stops at the vertex
            parts.append(_part(V, u, first, i, blends, corner))
            first, blends, corner = i, [], False
    parts.append(_part(V, u, first, len(V) - 1, blends, corner))
    return parts


@contextlib.contextmanager
def _quiet_drake():
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        drake_log.setLevel(level)


def velocity_limits(plant) -> np.ndarray:
    """The plant's joint velocity limits (a joint without one: unlimited)."""
    v = np.abs(np.asarray(plant.GetVelocityUpperLimits(), dtype=float))
    return np.where(v > 0.0, v, np.inf)


def acceleration_limits(plant, default_rad_s2: float) -> np.ndarray:
    """The plant's acceleration limits where finite, else the configured default."""
    a = np.asarray(plant.GetAccelerationUpperLimits(), dtype=float)
    return np.where(np.isfinite(a) & (a > 0), a, default_rad_s2)


def _toppra(part: BlendedPart, plant, v: np.ndarray, a: np.ndarray,
            config: PostprocessConfig) -> float | None:
    """TOPPRA's duration of one part (None if it finds no parameterization)."""
    pp = part.path
    options = CalcGridPointsOptions(max_err=config.toppra_max_err_rad,
                                    max_iter=100, max_seg_length=config.toppra_max_seg_rad,
                                    min_points=config.toppra_min_points)
    base = np.asarray(Toppra.CalcGridPoints(pp, options)).ravel()
    anchors = np.concatenate([[pp.start_time(), pp.end_time()], part.grid])
    base = base[np.min(np.abs(base[:, None] - anchors[None, :]), axis=1) > GRID_GAP]
    toppra = Toppra(pp, plant, np.unique(np.concatenate([anchors, base])))
    toppra.AddJointVelocityLimit(-v, v)
    toppra.AddJointAccelerationLimit(-a, a)
    with _quiet_drake():  # a failure here is data (the rest-to-rest bound), not an error to log
        result = toppra.SolvePathParameterization()
    return None if result is None else float(result.end_time())


@dataclass(frozen=True)
class PathDuration:
    """The execution time of a post-processed path and how it was found."""

    seconds: float
    bounded: int
    """Parts (between stops) whose TOPPRA timing failed or exceeded their rest-to-rest timing,
    which was taken instead: TOPPRA's answer is never above a timing known to be feasible."""


def toppra_duration(certifier: Certifier, path: np.ndarray,
                    config: PostprocessConfig) -> PathDuration:
    """Time-optimal duration of the blended path under the arm's limits, part by part.

    A part's rest-to-rest timing along its vertices (:mod:`~toolbox.manipulation.judge.timing`,
    stopping at every corner) is feasible on the certified path, so it bounds the part's
    optimal time: TOPPRA's duration is taken where it is below it, else the bound (and the part
    counts in :attr:`PathDuration.bounded`). A part without a corner is one straight motion,
    timed exactly in closed form."""
    plant = certifier.model.plant
    v = velocity_limits(plant)
    a = acceleration_limits(plant, config.acceleration_limit_rad_s2)
    total, bounded = 0.0, 0
    for part in blended_path(certifier, path, config):
        bound = sum(m.duration for m in timing.motions(part.vertices, v, a))
        found = None if part.path is None else _toppra(part, plant, v, a, config)
        if found is None or found > bound:
            bounded += part.path is not None
            found = bound
        total += found
    return PathDuration(total, bounded)


@dataclass(frozen=True)
class Postprocessed:
    trajectory: np.ndarray  # the shortcut path's vertices
    shortcuts: int
    proxy_s: float
    proxy_raw_s: float
    toppra_s: float
    toppra_raw_s: float
    queries: int
    toppra_bounded: int = 0  # parts of the path timed by the rest-to-rest bound (PathDuration)
    toppra_raw_bounded: int = 0  # the same for the raw path

    def arrays(self) -> dict[str, np.ndarray]:
        return {"toppra_s": np.array([self.toppra_s]), "toppra_raw_s": np.array([self.toppra_raw_s]),
                "proxy_raw_s": np.array([self.proxy_raw_s]),
                "toppra_bounded": np.array([self.toppra_bounded]),
                "toppra_raw_bounded": np.array([self.toppra_raw_bounded])}


def postprocess(certifier: Certifier, raw: np.ndarray, seed: np.random.SeedSequence,
                config: PostprocessConfig, max_speed_rad_s: float,
                time_raw: bool = True) -> Postprocessed:
    """Shortcut a certified trajectory and time both it and (``time_raw``) the raw one; the
    raw path's timing is a measure for reports and changes nothing else."""
    start = certifier.queries
    rng = np.random.default_rng(seed)
    path, taken = shortcut(certifier, raw, rng, config) if config.shortcut else (_dedupe(raw), 0)
    untimed = PathDuration(float("nan"), 0)
    raw_time = (toppra_duration(certifier, raw, config) if config.toppra and time_raw
                else untimed)
    post_time = toppra_duration(certifier, path, config) if config.toppra else untimed
    return Postprocessed(path, taken, execution_time_s(path, max_speed_rad_s),
                         execution_time_s(raw, max_speed_rad_s), post_time.seconds,
                         raw_time.seconds, certifier.queries - start, post_time.bounded,
                         raw_time.bounded)
