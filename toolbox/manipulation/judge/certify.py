"""Certified success: a trajectory succeeds only when every edge is *proven* collision-free.

Every final trajectory, whatever produced it (CHOMP, KinematicTrajectoryOptimization, the
RRTConnect fallback, the straight line), passes through :func:`certify`; the planner's own
opinion of its result is never consulted. A sampled edge check can step over a thin contact;
a proof cannot.

**The bound.** Joint ``j`` is revolute about its axis. A point ``p`` of the robot moves with
``ṗ = Σ_j (z_j × (p − o_j)) q̇_j``, and ``|z_j × (p − o_j)|`` is the distance of ``p`` from axis
``j``. Let ``R[j, k]`` bound that distance for every point of link ``k``'s collision geometry in
*every* configuration (:class:`MotionBound`, from the kinematic chain: for ``j = k`` the largest
distance of the link's geometry from its own axis; for ``j < k`` the distance of joint ``j+1``'s
origin from axis ``j``, plus the lengths of the chain offsets ``j+1 … k``, plus the largest
distance of link ``k``'s geometry from its own origin). Along the straight edge
``q(t) = q_a + t Δ`` every point of link ``k`` then travels at most
``|t − m| · Σ_{j ≤ k} R[j, k] |Δ_j|`` from where it is at ``q(m)``. Relative to link ``a``, a point
of link ``b > a`` moves only with joints ``a+1 … b``: ``|t − m| · Σ_{a < j ≤ b} R[j, b] |Δ_j|``,
which covers self collision (distances between bodies do not change under a common rigid
motion).

**The proof.** At the midpoint ``m`` of an uncovered interval the checker reports the signed
distance ``d`` of every robot–environment and (unfiltered) robot–robot body pair within an
influence distance ``I`` (``SceneGraphCollisionChecker.CalcRobotClearance``; pairs beyond ``I``
are at least ``I`` apart). For each pair with motion bound ``L`` per unit of ``t`` the pair stays
at least ``margin_m`` apart for ``|t − m| ≤ (d − margin_m) / L``; the smallest such radius ``s``
over all pairs (``I`` and the largest ``L`` for the unreported ones) covers
``[m − s, m + s]``. What is left of the interval is split in two and proven the same way,
breadth first, until everything is covered (certified), a configuration is closer than
``margin_m`` (collision), an interval shorter than ``min_step_rad`` cannot be covered, or the
query budget is spent (both: not certified). Joint limits are checked at the waypoints (the
limits are a box, so a straight edge between two points inside stays inside).
"""

from __future__ import annotations

import weakref
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from pydrake.planning import RobotCollisionType

from toolbox.manipulation.judge.config import CertificationConfig
from toolbox.manipulation.robot.plant import SceneModel
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.motion_bound import arm_motion_bound

_SELF = RobotCollisionType.kSelfCollision
#: a point this close (rad, ∞-norm) to a proven segment lies on it: the robot moves less than
#: ``4 m/rad · 1e-9 rad`` there, far below any margin
ON_SEGMENT_TOL_RAD = 1e-9


_TABLES: dict[int, tuple] = {}


def _pair_tables(model: SceneModel) -> tuple[dict, np.ndarray, dict]:
    """Per scene model (cached while it lives): body index -> link, the bound's coefficient
    rows per pair kind (environment link k -> row k; self pair a < b -> row n+1 + (n+1)a + b),
    and a cache of the kinds of body pairs met so far. The plant is held weakly: a large
    scene's model is freed when its scene is done with."""
    key = id(model.plant)
    entry = _TABLES.get(key)
    if entry is None or entry[0]() is not model.plant:
        bound = arm_motion_bound(model.robot)
        plant, kin = model.plant, arm_kinematics(model.robot)
        link = {int(plant.GetBodyByName(name, model.arm).index()): k
                for k, names in enumerate(kin.link_bodies) for name in names}
        W = np.concatenate([bound.env, bound.self_pairs.reshape(-1, kin.n_joints)])
        entry = (weakref.ref(plant), link, W, {})
        _TABLES[key] = entry
        while len(_TABLES) > 16:
            _TABLES.pop(next(iter(_TABLES)))
    return entry[1], entry[2], entry[3]


@dataclass(frozen=True)
class EdgeProof:
    proven: bool
    status: str  # "proven", "collision", "unproven: ...", "budget"
    queries: int
    closest_m: float  # the smallest pair distance met (inf when none was reported)


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`certify` on one trajectory."""

    success: bool
    status: str
    queries: int
    first_bad_edge: int | None = None
    closest_m: float = float("inf")


@dataclass
class Certifier:
    """Proves edges in one scene; remembers proven segments (sub-segments need no new query)."""

    model: SceneModel
    config: CertificationConfig
    queries: int = 0
    proven: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._link, self._W, self._kinds = _pair_tables(self.model)

    def _kind(self, robot: int, other: int, is_self: bool) -> int:
        key = (robot, other, is_self)
        code = self._kinds.get(key)
        if code is None:
            a = self._link[robot]
            if is_self:
                b = self._link[other]
                n1 = self._W.shape[1] + 1
                code = n1 + n1 * min(a, b) + max(a, b)
            else:
                code = a
            self._kinds[key] = code
        return code

    def radius(self, q: np.ndarray, L_kind: np.ndarray, reach: float) -> tuple[float, float]:
        """Largest ``r`` (at most about ``reach``) such that every configuration ``q + x`` with
        motion bound ``r · L`` keeps each pair ``margin_m`` apart, ``L_kind`` being the bound per
        unit of ``x`` for each pair kind; and the smallest distance reported at ``q``.

        One query, asking for pairs up to the distance that ``reach`` could use. The pairs'
        kinds are looked up only when the largest bound alone does not reach."""
        margin, L_max = self.config.margin_m, float(L_kind.max())
        influence = min(margin + L_max * reach * 1.01 + 1e-6, self.config.max_influence_m)
        self.queries += 1
        c = self.model.checker.CalcRobotClearance(q, influence)
        r = (influence - margin) / L_max if L_max > 0 else np.inf
        if c.size() == 0:
            return r, np.inf
        d = np.asarray(c.distances())
        closest = float(d.min())
        if closest <= margin:
            return 0.0, closest
        if L_max <= 0 or (closest - margin) / L_max >= min(r, reach):
            return min(r, (closest - margin) / L_max) if L_max > 0 else r, closest
        kinds = np.fromiter((self._kind(int(a), int(b), t == _SELF) for a, b, t in
                             zip(c.robot_indices(), c.other_indices(), c.collision_types())),
                            dtype=int, count=c.size())
        L = L_kind[kinds]
        moving = L > 0
        if moving.any():
            r = min(r, float(np.min((d[moving] - margin) / L[moving])))
        return max(r, 0.0), closest

    def ball_radius(self, q: np.ndarray, w: np.ndarray, cap: float) -> float:
        """Largest ``λ ≤ cap`` such that every configuration ``x`` with ``|x_j − q_j| ≤ λ w_j``
        (for every joint ``j``) is proven free: one query. A corner blend that stays in such a
        box around its vertex is then free too."""
        r, _ = self.radius(np.asarray(q, dtype=float), self._W @ np.abs(w), cap)
        return min(r, cap)

    def prove_edge(self, qa: np.ndarray, qb: np.ndarray, budget: int | None = None) -> EdgeProof:
        """Prove the straight edge qa → qb free (see the module docstring)."""
        qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
        cfg = self.config
        delta = qb - qa
        span = float(np.abs(delta).max())
        L_kind = self._W @ np.abs(delta)  # motion bound per unit of t, per pair kind
        budget = cfg.max_queries if budget is None else budget
        todo = deque([(0.0, 1.0)])
        used, closest = 0, float("inf")
        while todo:
            a, b = todo.popleft()
            if used >= budget:
                return EdgeProof(False, "budget", used, closest)
            m, half = 0.5 * (a + b), 0.5 * (b - a)
            s, near = self.radius(qa + m * delta, L_kind, half)
            used += 1
            closest = min(closest, near)
            if closest <= cfg.margin_m:
                return EdgeProof(False, "collision" if closest <= 0 else
                                 f"closer than the margin ({closest * 1e3:.3f} mm)", used, closest)
            if s >= half:
                continue
            if 2 * half * span <= cfg.min_step_rad:
                return EdgeProof(False, f"unproven: clearance {closest * 1e3:.3f} mm too small to "
                                 f"prove within a {cfg.min_step_rad:g} rad step", used, closest)
            todo.append((a, m - s))
            todo.append((m + s, b))
        self.proven.append((qa, qb))
        return EdgeProof(True, "proven", used, closest)

    def covered(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Whether qa → qb lies on one proven segment (so it is proven too)."""
        if not self.proven:
            return False
        A = np.array([s[0] for s in self.proven])
        D = np.array([s[1] for s in self.proven]) - A
        dd = np.einsum("ij,ij->i", D, D)
        ok = np.ones(len(A), dtype=bool)
        for p in (qa, qb):
            t = np.einsum("ij,ij->i", p - A, D) / np.where(dd > 0, dd, 1.0)
            off = np.abs(A + t[:, None] * D - p).max(axis=1)
            ok &= (off <= ON_SEGMENT_TOL_RAD) & (t >= -1e-12) & (t <= 1 + 1e-12)
        return bool(ok.any())


def certify(
    model: SceneModel | Certifier,
    trajectory: np.ndarray,
    config: CertificationConfig | None = None,
    *,
    q_lower: np.ndarray | None = None,
    q_upper: np.ndarray | None = None,
    edge_order: np.ndarray | None = None,
) -> Certificate:
    """Certify a (n, joints) piecewise-straight trajectory: joint limits at the waypoints, then
    every edge proven free (an edge on a segment the certifier has proven already needs no
    query), under one query budget. ``edge_order`` only changes which edges are tried first
    (the least clear ones, so that a colliding trajectory is rejected after a query or two)."""
    certifier = model if isinstance(model, Certifier) else Certifier(
        model, config or CertificationConfig())
    cfg = certifier.config
    kin = arm_kinematics(certifier.model.robot)
    lo = kin.q_lower if q_lower is None else q_lower
    hi = kin.q_upper if q_upper is None else q_upper
    traj = np.asarray(trajectory, dtype=float)
    if not (np.all(traj >= lo - cfg.limit_tolerance_rad) and np.all(traj <= hi + cfg.limit_tolerance_rad)):
        return Certificate(False, "joint limits violated", 0)
    n_edges = len(traj) - 1
    order = list(range(n_edges)) if edge_order is None else [int(i) for i in edge_order]
    if sorted(order) != list(range(n_edges)):
        raise ValueError("edge_order must be a permutation of the trajectory's edges")
    if n_edges == 0:
        order, traj = [0], np.vstack([traj, traj])
    start = certifier.queries
    closest = float("inf")
    for i in order:
        if certifier.covered(traj[i], traj[i + 1]):
            continue
        proof = certifier.prove_edge(traj[i], traj[i + 1],
                                     budget=cfg.max_queries - (certifier.queries - start))
        closest = min(closest, proof.closest_m)
        if not proof.proven:
            status = "collision" if proof.status == "collision" else f"not certified ({proof.status})"
            return Certificate(False, f"{status} on edge {i}", certifier.queries - start, i, closest)
    return Certificate(True, "certified", certifier.queries - start, None, closest)
