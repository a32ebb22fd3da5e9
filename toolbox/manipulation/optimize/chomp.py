"""CHOMP in numpy (Ratliff et al. 2009): covariant gradient descent on a discretized trajectory.

The trajectory is ``n`` waypoints with fixed ends. The objective is a smoothness term
``½‖Kξ + e‖²`` (K the finite-difference velocity matrix, e the fixed ends, metric A = KᵀK) plus
an obstacle cost on the arm's collision spheres against the scene's boxes (analytic signed
distances, :mod:`toolbox.manipulation.scene.obstacles`), with CHOMP's ε-smoothed hinge
``c(d) = −d + ε/2`` (d < 0), ``(d − ε)²/(2ε)`` (0 ≤ d < ε), 0 beyond. Each step moves the
trajectory along ``−A⁻¹∇``, which spreads a local push smoothly over the whole trajectory.
Optionally the same hinge keeps pairs of the arm's own spheres apart
(:mod:`toolbox.manipulation.optimize.self_collision`), and with ``edge_samples`` both terms are also
taken at configurations inside every edge.

Kinematics are the batched numpy forward kinematics of
:class:`~toolbox.manipulation.robot.kinematics.ArmKinematics` (checked against the Drake plant in
tests). Obstacle gradients use ``Jᵀv`` without forming J: for a revolute joint with axis z at
o, ``(z × (p − o))·v = z·(p × v) − z·(o × v)``, summed over the spheres the joint moves.

Distances are measured only for the sphere pairs a broad phase cannot rule out
(:mod:`toolbox.manipulation.scene.broad_phase`); every value is the dense computation's. With
``kernel: numba`` the link poses, the sphere centres, the obstacle and self-collision terms,
the clearances and the chain rule come from the compiled loops of
:mod:`toolbox.manipulation.optimize.kernels` and
:mod:`toolbox.manipulation.optimize.chain_kernels` instead (equal to rounding).

CHOMP stops on its iteration budget, once clear (``early_stop``; with ``early_stop_ends`` the
clearance asked for is at most what the fixed ends allow) or, with ``stall_iterations``, once
its obstacle cost stops falling; its time limit is a safety net that names itself in the
status when it fires. The result is a trajectory; whether
it succeeded is for :func:`toolbox.manipulation.judge.certify.certify` to say.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from toolbox.manipulation.scene.broad_phase import near_obstacles
from toolbox.manipulation.scene.obstacles import ObstacleSet, signed_distance_gradient
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.robot.kinematics import ArmKinematics
from toolbox.manipulation.optimize.self_collision import SelfCollisionPairs, pair_clearance, self_forces


@dataclass(frozen=True)
class ChompResult:
    trajectory: np.ndarray  # (n_waypoints, n_joints)
    iterations: int
    time_s: float
    status: str
    min_clearance_m: float  # CHOMP's own sphere model, at the waypoints


@dataclass(frozen=True)
class SelfTerm:
    """CHOMP's self-collision term: keep ``pairs`` apart by ``epsilon_m``, at ``weight``
    times the obstacle term's push."""

    pairs: SelfCollisionPairs
    weight: float
    epsilon_m: float


@dataclass(frozen=True)
class SmoothnessMetric:
    """K, A = KᵀK and A⁻¹ for ``n`` interior waypoints (cached per size)."""

    K: np.ndarray
    A_inv: np.ndarray

    @staticmethod
    def for_size(n: int) -> SmoothnessMetric:
        K = np.zeros((n + 1, n))
        K[np.arange(n), np.arange(n)] = 1.0
        K[np.arange(1, n + 1), np.arange(n)] = -1.0
        A = K.T @ K
        return SmoothnessMetric(K, np.linalg.inv(A))


_METRICS: dict[int, SmoothnessMetric] = {}


def _metric(n: int) -> SmoothnessMetric:
    if n not in _METRICS:
        _METRICS[n] = SmoothnessMetric.for_size(n)
    return _METRICS[n]


def _hinge(d: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """CHOMP's ε-smoothed obstacle cost and its derivative."""
    cost = np.where(d < 0.0, -d + 0.5 * eps, np.where(d < eps, (d - eps) ** 2 / (2 * eps), 0.0))
    grad = np.where(d < 0.0, -1.0, np.where(d < eps, (d - eps) / eps, 0.0))
    return cost, grad


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product (np.cross spends most of its time normalizing axes)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


_ONEHOT: dict[int, np.ndarray] = {}


def _link_onehot(kin: ArmKinematics) -> np.ndarray:
    key = id(kin)
    if key not in _ONEHOT:
        _ONEHOT[key] = (np.arange(kin.n_joints + 1)[:, None] == kin.sphere_link[None, :]).astype(float)
    return _ONEHOT[key]


def _compiled_terms(kin: ArmKinematics, poses: np.ndarray, centers: np.ndarray,
                    boxes: ObstacleSet, eps: float, self_term: SelfTerm | None,
                    cap_m: float | None):
    """The workspace gradient at each sphere, the cost and the clearances of
    :func:`obstacle_gradient`, from the compiled kernels."""
    from toolbox.manipulation.optimize.kernels import obstacle_forces, pair_forces

    v, costs, clearances = obstacle_forces(kin, poses, centers, boxes, eps, cap_m)
    if self_term is not None:
        v_self, cost_self, apart = pair_forces(kin, poses, centers, self_term.pairs,
                                               self_term.epsilon_m, cap_m)
        v = v + self_term.weight * v_self
        costs = costs + self_term.weight * cost_self
        clearances = np.minimum(clearances, apart)
    return v, costs, clearances


def compiled_obstacle_gradient(
    kin: ArmKinematics, q: np.ndarray, boxes: ObstacleSet, eps: float,
    self_term: SelfTerm | None = None, cap_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`obstacle_gradient` from the compiled kernels (``kernel: numba``): the link poses,
    the sphere centres, the obstacle and self-collision terms and the chain rule."""
    from toolbox.manipulation.optimize import chain_kernels

    poses = chain_kernels.link_poses(kin, q)
    centers = chain_kernels.sphere_centers(kin, poses)
    v, costs, clearances = _compiled_terms(kin, poses, centers, boxes, eps, self_term, cap_m)
    return chain_kernels.joint_gradient(kin, poses, centers, v), costs, clearances


def _gradient(kernel: str):
    """The obstacle gradient ``kernel`` names (looked up at each call)."""
    return obstacle_gradient if kernel == "numpy" else compiled_obstacle_gradient


def obstacle_gradient(
    kin: ArmKinematics, q: np.ndarray, boxes: ObstacleSet, eps: float,
    self_term: SelfTerm | None = None, cap_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Obstacle cost gradient in joint space for each configuration (with ``self_term``, the
    self-collision pairs' too).

    Returns (gradient (B, n), cost (B,), smallest sphere clearance at each configuration (B,):
    to the boxes, and with ``self_term`` between the pairs too). With ``cap_m`` a clearance
    above it (and above the term's ε) is given as that: enough to compare with ``cap_m``, and
    the broad phase then measures only the pairs within the ε.
    """
    poses = kin.link_poses(q)
    centers = kin.sphere_centers(q, poses)  # (B, S, 3)
    n_b, n_s = centers.shape[:2]
    # the sphere-box pairs within eps (in the dense order) and each configuration's clearance
    b_idx, s_idx, k_idx, d, clearances = near_obstacles(
        kin, poses, centers, boxes, eps if cap_m is None else max(eps, cap_m),
        exact_minimum=cap_m is None)
    active = d < eps
    b_idx, s_idx, k_idx = b_idx[active], s_idx[active], k_idx[active]
    cost, dc = _hinge(d[active], eps)
    g = signed_distance_gradient(centers[b_idx, s_idx], boxes, k_idx) * dc[:, None]
    flat = b_idx * n_s + s_idx
    v = np.stack([np.bincount(flat, g[:, i], minlength=n_b * n_s) for i in range(3)], axis=1)
    v = v.reshape(n_b, n_s, 3)  # workspace gradient at each sphere
    costs = np.bincount(b_idx, cost, minlength=n_b)
    if self_term is not None:
        v_self, cost_self, apart = self_forces(kin, self_term.pairs, poses, centers, _hinge,
                                               self_term.epsilon_m, cap_m)
        v = v + self_term.weight * v_self
        costs = costs + self_term.weight * cost_self
        clearances = np.minimum(clearances, apart)
    return _joint_gradient(kin, poses, centers, v), costs, clearances


def _joint_gradient(kin: ArmKinematics, poses: np.ndarray, centers: np.ndarray,
                    v: np.ndarray) -> np.ndarray:
    """The joint-space gradient (B, n) of workspace gradients ``v`` (B, S, 3) at the spheres."""
    pxv = _cross(centers, v)  # (B, S, 3)
    # sums over spheres by link, then suffix sums: joint j moves links j..n
    onehot = _link_onehot(kin)  # (n+1, S)
    by_link_pxv = onehot @ pxv  # (B, n+1, 3)
    by_link_v = onehot @ v
    suffix_pxv = np.cumsum(by_link_pxv[:, ::-1], axis=1)[:, ::-1][:, 1:]  # (B, n, 3)
    suffix_v = np.cumsum(by_link_v[:, ::-1], axis=1)[:, ::-1][:, 1:]
    return kin.joint_space_gradient(poses, suffix_pxv, suffix_v)


def min_clearance(kin: ArmKinematics, q: np.ndarray, boxes: ObstacleSet,
                  self_term: SelfTerm | None = None, kernel: str = "numpy") -> float:
    """Smallest sphere-to-box clearance over all configurations ``q`` (with ``self_term``,
    the smallest pair distance too)."""
    if kernel == "numba":  # an ε of -inf: no pair pays, the clearances are exact
        from toolbox.manipulation.optimize import chain_kernels

        poses = chain_kernels.link_poses(kin, q)
        centers = chain_kernels.sphere_centers(kin, poses)
        return float(_compiled_terms(kin, poses, centers, boxes, -np.inf, None if self_term is None
                                     else SelfTerm(self_term.pairs, 0.0, -np.inf), None)[2].min())
    poses = kin.link_poses(np.atleast_2d(q))  # once, for both distances
    centers = kin.sphere_centers(None, poses)
    smallest = float(clearance(kin, q, boxes, poses, centers).min())
    if self_term is not None:
        smallest = min(smallest, float(pair_clearance(kin, self_term.pairs, poses, centers).min()))
    return smallest


def _midpoints_clear(kin: ArmKinematics, full: np.ndarray, waypoint_clearance: np.ndarray,
                     boxes: ObstacleSet, threshold: float, first: int = 4,
                     self_term: SelfTerm | None = None, kernel: str = "numpy") -> bool:
    """Whether every edge midpoint of ``full`` clears the boxes by ``threshold``: the
    ``first`` midpoints beside the least clear interior waypoints are checked before the
    rest, so a run that is not clear yet usually pays for a few midpoints, not all of them
    (the answer is the same as checking all at once)."""
    mids = 0.5 * (full[1:] + full[:-1])
    beside = np.minimum(np.concatenate([[np.inf], waypoint_clearance]),
                        np.concatenate([waypoint_clearance, [np.inf]]))  # per midpoint
    order = np.argsort(beside, kind="stable")
    head, rest = order[:first], order[first:]
    if min_clearance(kin, mids[head], boxes, self_term, kernel) < threshold:
        return False
    return not len(rest) or min_clearance(kin, mids[rest], boxes, self_term, kernel) >= threshold


def _with_edge_samples(kin: ArmKinematics, q_start: np.ndarray, xi: np.ndarray,
                       q_goal: np.ndarray, boxes: ObstacleSet, eps: float,
                       samples: int, self_term: SelfTerm | None = None,
                       cap_m: float | None = None, kernel: str = "numpy"
                       ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """:func:`obstacle_gradient` at the waypoints and at ``samples`` evenly spaced
    configurations inside every edge (the fixed end edges too), each sample's gradient spread
    onto its edge's two waypoints by its interpolation weights; divided by ``1 + samples``, so a
    smooth field pushes a waypoint as hard as without samples. Returns (gradient (n, J), the
    waypoints' clearances (n,), the samples' smallest clearance, the summed cost of both)."""
    n, J = xi.shape
    full = np.vstack([q_start, xi, q_goal])
    t = np.arange(1, samples + 1) / (samples + 1)
    inside = full[:-1, None, :] * (1.0 - t)[None, :, None] + full[1:, None, :] * t[None, :, None]
    g, cost, c = _gradient(kernel)(kin, np.vstack([xi, inside.reshape(-1, J)]), boxes, eps,
                                   self_term, cap_m)
    g_edge = g[n:].reshape(n + 1, samples, J)
    spread = np.zeros((n + 2, J))
    spread[:-1] += np.einsum("emj,m->ej", g_edge, 1.0 - t)
    spread[1:] += np.einsum("emj,m->ej", g_edge, t)
    return (g[:n] + spread[1:-1]) / (1 + samples), c[:n], float(c[n:].min()), float(cost.sum())


_WARMED: set[tuple[bool, ...]] = set()
"""The code paths whose compiled kernels this process has run (see :func:`_warm_up`)."""


def _warm_up(seed_waypoints, kin, boxes, config: ChompConfig, limit_margin_rad, self_pairs) -> None:
    """With ``kernel: numba``, run the code paths of ``config`` once per process before any
    optimization is timed: numba compiles a kernel at its first call (seconds, or a cache
    load), which must not count against the wall-clock safety net of a real run. A run
    without a time limit and of two iterations; its result is dropped."""
    paths = (config.edge_samples > 0, config.self_collision_weight > 0.0, config.early_stop,
             config.early_stop_ends)
    if config.kernel != "numba" or paths in _WARMED:
        return
    _WARMED.add(paths)
    dry = config.model_copy(update={"max_iterations": 2, "time_limit_s": float("inf")})
    optimize(seed_waypoints, kin, boxes, dry, limit_margin_rad, self_pairs)


def optimize(
    seed_waypoints: np.ndarray,
    kin: ArmKinematics,
    boxes: ObstacleSet,
    config: ChompConfig,
    limit_margin_rad: float = 0.01,
    self_pairs: SelfCollisionPairs | None = None,
) -> ChompResult:
    """Run CHOMP from the seed's waypoints; the ends stay fixed. ``self_pairs`` (needed when
    ``config.self_collision_weight`` is positive) are the sphere pairs its self-collision
    term keeps apart."""
    _warm_up(seed_waypoints, kin, boxes, config, limit_margin_rad, self_pairs)
    t0 = time.perf_counter()
    traj = np.array(seed_waypoints, dtype=float)
    q_start, q_goal = traj[0], traj[-1]
    xi = traj[1:-1].copy()
    n = len(xi)
    if n == 0:
        return ChompResult(traj, 0, time.perf_counter() - t0, "no interior waypoints",
                           min_clearance(kin, traj, boxes, kernel=config.kernel))
    metric = _metric(n)
    e = np.zeros((n + 1, kin.n_joints))
    e[0], e[-1] = -q_start, q_goal
    smooth_offset = metric.K.T @ e
    lo, hi = kin.q_lower + limit_margin_rad, kin.q_upper - limit_margin_rad
    self_term = None
    if config.self_collision_weight > 0.0:
        if self_pairs is None:
            raise ValueError("self_collision_weight > 0 needs the robot's self_pairs")
        self_term = SelfTerm(self_pairs, config.self_collision_weight,
                             config.self_collision_epsilon_m)
    # the clearances are only compared with the early stop's threshold: capped there, the
    # broad phase measures only the pairs within the ε
    stop_at = config.early_stop_clearance_m
    if config.early_stop and config.early_stop_ends:
        ends = min_clearance(kin, np.vstack([q_start, q_goal]), boxes, self_term, config.kernel)
        stop_at = min(stop_at, ends - 0.5 * abs(ends))
    best_cost, best_at = np.inf, 1  # the stall test's best obstacle cost, and when it was had
    status = "iteration limit"
    iterations = 0
    for iterations in range(1, config.max_iterations + 1):
        if config.edge_samples:
            g_obs, clearances, inside, cost = _with_edge_samples(
                kin, q_start, xi, q_goal, boxes, config.epsilon_m, config.edge_samples,
                self_term, stop_at, config.kernel)
        else:
            g_obs, costs, clearances = _gradient(config.kernel)(
                kin, xi, boxes, config.epsilon_m, self_term, stop_at)
            inside, cost = np.inf, float(costs.sum())
        if (config.early_stop and iterations > 1
                and min(clearances.min(), inside) >= stop_at):
            # clear at the waypoints; check the midpoints too before stopping
            if _midpoints_clear(kin, np.vstack([q_start, xi, q_goal]), clearances, boxes,
                                stop_at, self_term=self_term, kernel=config.kernel):
                status = "clear"
                iterations -= 1
                break
        if cost < (1.0 - config.stall_improvement) * best_cost:
            best_cost, best_at = cost, iterations
        elif config.stall_iterations and iterations - best_at >= config.stall_iterations:
            status = "stalled"
            iterations -= 1
            break
        g_smooth = metric.K.T @ (metric.K @ xi) + smooth_offset
        grad = config.smoothness_weight * g_smooth + config.obstacle_weight * g_obs
        step = config.step_size * (metric.A_inv @ grad)
        norms = np.linalg.norm(step, axis=1)
        biggest = norms.max()
        if biggest > config.max_step_rad:
            step *= config.max_step_rad / biggest
        xi = np.clip(xi - step, lo, hi)
        if time.perf_counter() - t0 > config.time_limit_s:
            status = "time limit (wall-clock safety net fired: result depends on load)"
            break
    full = np.vstack([q_start, xi, q_goal])
    return ChompResult(full, iterations, time.perf_counter() - t0, status,
                       min_clearance(kin, full, boxes, kernel=config.kernel))
