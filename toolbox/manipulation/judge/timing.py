"""A time parameterization of the certified path itself, for a query's answer.

The final certificate proves a piecewise-straight path (its vertices, float64). An arm cannot
follow a corner of such a path at speed with bounded acceleration, so the path is timed
rest to rest between corners: every maximal run of collinear edges is one straight motion
``q(t) = q_a + s(t) (q_b − q_a)``, ``s`` rising from 0 to 1 along the time-optimal
trapezoidal (or triangular) profile under the arm's joint velocity and acceleration limits
(the same limits as the TOPPRA timing of post-processing). Every position of the timed
trajectory lies on the certified path; the straight segments between consecutive samples
do too, because the samples include every vertex's time.

Each phase of a profile is a polynomial of degree at most two in time, so the trajectory is
exactly a cubic Hermite interpolation of the positions and velocities at the phase
boundaries (:func:`hermite_knots`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: two unit edge directions closer than this (∞-norm) are one straight motion
COLLINEAR_TOL = 1e-12
#: sample period of the timed trajectory's arrays, s
SAMPLE_PERIOD_S = 0.01


@dataclass(frozen=True)
class Motion:
    """One rest-to-rest straight motion from ``start`` by ``delta`` beginning at ``t0``."""

    t0: float
    start: np.ndarray
    delta: np.ndarray
    end: np.ndarray  # the path's vertex it ends at (exactly)
    t_accel: float  # duration of the acceleration (and of the deceleration) phase
    t_coast: float
    peak: float  # largest ds/dt
    accel: float  # d²s/dt² while accelerating

    @property
    def duration(self) -> float:
        return 2.0 * self.t_accel + self.t_coast

    def s_and_rate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Path fraction ``s`` and ``ds/dt`` at times ``t`` (relative to ``t0``)."""
        ta, tc, T = self.t_accel, self.t_coast, self.duration
        t = np.clip(t, 0.0, T)
        rising = t < ta
        falling = t > ta + tc
        s_accel = 0.5 * self.accel * ta * ta
        left = T - t
        s = np.where(rising, 0.5 * self.accel * t * t,
                     np.where(falling, 1.0 - 0.5 * self.accel * left * left,
                              s_accel + self.peak * (t - ta)))
        rate = np.where(rising, self.accel * t, np.where(falling, self.accel * left, self.peak))
        return s, rate

    def breaks(self) -> list[float]:
        """The phase boundaries, relative to ``t0`` (zero-length phases left out)."""
        out = [0.0, self.t_accel]
        if self.t_coast > 0.0:
            out.append(self.t_accel + self.t_coast)
        out.append(self.duration)
        return out


def _runs(path: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``(a, b)`` of collinear, same-direction edges between vertices a..b."""
    d = np.diff(path, axis=0)
    u = d / np.linalg.norm(d, axis=1)[:, None]
    runs, a = [], 0
    for i in range(1, len(d)):
        if np.abs(u[i] - u[i - 1]).max() >= COLLINEAR_TOL:
            runs.append((a, i))
            a = i
    runs.append((a, len(d)))
    return runs


def _motion(t0: float, start: np.ndarray, end: np.ndarray, v_max: np.ndarray,
            a_max: np.ndarray) -> Motion:
    delta = end - start
    moving = np.abs(delta) > 0.0
    with np.errstate(divide="ignore"):
        peak = float(np.min(v_max[moving] / np.abs(delta[moving])))  # inf when unlimited
        accel = float(np.min(a_max[moving] / np.abs(delta[moving])))
    if peak * peak / accel >= 1.0:  # triangular: the velocity limit is never reached
        t_accel = float(np.sqrt(1.0 / accel))
        return Motion(t0, start, delta, end, t_accel, 0.0, accel * t_accel, accel)
    t_accel = peak / accel
    return Motion(t0, start, delta, end, t_accel, (1.0 - peak * t_accel) / peak, peak, accel)


def motions(path: np.ndarray, v_max: np.ndarray, a_max: np.ndarray) -> list[Motion]:
    """The rest-to-rest motions of a ``(n, joints)`` path under per-joint limits (a velocity
    limit may be infinite; acceleration limits must be finite and positive). Repeated
    vertices are skipped; a path that does not move has no motion."""
    path = np.asarray(path, dtype=float)
    keep = np.concatenate([[True], np.abs(np.diff(path, axis=0)).max(axis=1) > 0.0])
    path = path[keep]
    if len(path) < 2:
        return []
    out, t0 = [], 0.0
    for a, b in _runs(path):
        motion = _motion(t0, path[a], path[b], np.asarray(v_max, float), np.asarray(a_max, float))
        out.append(motion)
        t0 += motion.duration
    return out


def sample(path: np.ndarray, found: list[Motion], period_s: float = SAMPLE_PERIOD_S
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times_s, positions, velocities)``: every ``period_s`` and at every phase boundary.
    The first and last positions are the path's first and last vertices exactly."""
    path = np.asarray(path, dtype=float)
    if not found:
        return np.zeros(1), path[:1].copy(), np.zeros((1, path.shape[1]))
    total = found[-1].t0 + found[-1].duration
    knots = np.concatenate([np.arange(0.0, total, period_s),
                            [m.t0 + b for m in found for b in m.breaks()]])
    times = np.unique(knots)
    positions = np.empty((len(times), path.shape[1]))
    velocities = np.empty_like(positions)
    starts = np.array([m.t0 for m in found])
    which = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(found) - 1)
    for k, m in enumerate(found):
        rows = which == k
        s, rate = m.s_and_rate(times[rows] - m.t0)
        positions[rows] = np.where((s >= 1.0)[:, None], m.end, m.start + s[:, None] * m.delta)
        velocities[rows] = rate[:, None] * m.delta
    positions[0], positions[-1] = path[0], path[-1]
    velocities[-1] = 0.0
    return times, positions, velocities


def hermite_knots(found: list[Motion]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, positions and velocities at the phase boundaries (strictly increasing times):
    a cubic Hermite through them is the timed trajectory exactly."""
    times, positions, velocities = [], [], []
    for m in found:
        for b in m.breaks()[(1 if times else 0):]:
            s, rate = m.s_and_rate(np.array([b]))
            times.append(m.t0 + b)
            positions.append(m.end if s[0] >= 1.0 else m.start + s[0] * m.delta)
            velocities.append(rate[0] * m.delta)
    times = np.array(times)
    keep = np.concatenate([[True], np.diff(times) > 0.0])  # a coast too short to be a phase
    return times[keep], np.array(positions)[keep], np.array(velocities)[keep]
