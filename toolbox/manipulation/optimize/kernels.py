"""CHOMP's compiled hot path (numba): the sphere–obstacle and the sphere-pair hinge terms.

The numpy path (:func:`toolbox.manipulation.scene.broad_phase.near_obstacles`,
:func:`toolbox.manipulation.scene.obstacles.signed_distance_gradient`,
:func:`toolbox.manipulation.optimize.self_collision.self_forces`) is the reference; these
kernels compute the same quantities in one compiled loop per term, with the broad phase's
bounding spheres (links', clusters') deciding which pairs are measured and each shape's
expressions written out in the order numpy evaluates them. Sums over pairs run in the
reference's order, so the results agree with it to rounding
(tests/manipulation/optimize/test_kernels.py), not necessarily bit for bit.

A configuration whose sphere centres hold a NaN gets a NaN clearance, as in the reference; its
finite spheres take their forces when the clearance is capped, none when it is exact (the
broad phase's bounds are then NaN and nothing is measured there). Compiled without fastmath
(:mod:`toolbox.manipulation.optimize.jit`).
"""

from __future__ import annotations

import numpy as np

from toolbox.manipulation.optimize import chain_kernels
from toolbox.manipulation.optimize.jit import NAN, compiled, nan_max, nan_min, sign
from toolbox.manipulation.robot.kinematics import ArmKinematics
from toolbox.manipulation.scene.broad_phase import arm_clusters, link_bounds, pair_table
from toolbox.manipulation.scene.obstacles import ObstacleSet

@compiled
def _distance(x, y, z, k, kinds, centers, rotations, sizes, planes, grad):
    """Signed distance of the point ``(x, y, z)`` to obstacle ``k`` of the packed arrays; with
    ``grad`` of length 3 its gradient is written there (``grad`` of length 0: the distance
    only). Indexed element by element: views of the arrays cost more than the distance."""
    kind = kinds[k]
    rx, ry, rz = x - centers[k, 0], y - centers[k, 1], z - centers[k, 2]
    want = grad.shape[0] == 3
    if kind == 0:  # a box turned about z: _yaw_box_parts / _yaw_box_gradient
        cos, sin = rotations[k, 0, 0], rotations[k, 1, 0]
        lx = cos * rx + sin * ry
        ly = cos * ry - sin * rx
        qx, qy, qz = abs(lx) - sizes[k, 0], abs(ly) - sizes[k, 1], abs(rz) - sizes[k, 2]
        px, py, pz = nan_max(qx, 0.0), nan_max(qy, 0.0), nan_max(qz, 0.0)
        outside = np.sqrt(px * px + py * py + pz * pz)
        q_max = nan_max(nan_max(qx, qy), qz)
        d = outside + nan_min(q_max, 0.0)
        if want:
            if outside > 1e-12:
                gx, gy, gz = px / outside, py / outside, pz / outside
            else:  # the first largest face (np.argmax)
                gx, gy, gz = 0.0, 0.0, 0.0
                if qx >= qy and qx >= qz:
                    gx = 1.0
                elif qy >= qz:
                    gy = 1.0
                else:
                    gz = 1.0
            gx, gy, gz = gx * sign(lx), gy * sign(ly), gz * sign(rz)
            grad[0] = cos * gx - sin * gy
            grad[1] = sin * gx + cos * gy
            grad[2] = gz
        return d
    if kind == 3:  # a sphere
        norm = np.sqrt(rx * rx + ry * ry + rz * rz)
        if want:
            at_centre = norm <= 1e-12
            inv = 1.0 / (1.0 if at_centre else norm)
            grad[0] = 1.0 if at_centre else rx * inv
            grad[1] = ry * inv
            grad[2] = rz * inv
        return norm - sizes[k, 0]
    lx = rx * rotations[k, 0, 0] + ry * rotations[k, 1, 0] + rz * rotations[k, 2, 0]  # R_WL^T r
    ly = rx * rotations[k, 0, 1] + ry * rotations[k, 1, 1] + rz * rotations[k, 2, 1]
    lz = rx * rotations[k, 0, 2] + ry * rotations[k, 1, 2] + rz * rotations[k, 2, 2]
    if kind == 4:  # a convex hull: its largest face distance
        best, d = 0, -np.inf
        for m in range(planes.shape[1]):
            face = planes[k, m, 0] * lx + planes[k, m, 1] * ly + planes[k, m, 2] * lz + planes[k, m, 3]
            if face > d or np.isnan(face):
                best, d = m, face
                if np.isnan(face):
                    break
        if want:
            for i in range(3):
                grad[i] = rotations[k, i, 0] * planes[k, best, 0] + rotations[k, i, 1] * planes[k, best, 1] \
                    + rotations[k, i, 2] * planes[k, best, 2]
        return d
    radial = 0.0
    if kind == 1:  # a box
        q0, q1, q2 = abs(lx) - sizes[k, 0], abs(ly) - sizes[k, 1], abs(lz) - sizes[k, 2]
        p0, p1, p2 = nan_max(q0, 0.0), nan_max(q1, 0.0), nan_max(q2, 0.0)
        outside = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        q_max = nan_max(nan_max(q0, q1), q2)
    else:  # a cylinder
        radial = np.sqrt(lx * lx + ly * ly)
        q0, q1, q2 = radial - sizes[k, 0], abs(lz) - sizes[k, 1], -np.inf
        p0, p1, p2 = nan_max(q0, 0.0), nan_max(q1, 0.0), 0.0
        outside = np.sqrt(p0 * p0 + p1 * p1)
        q_max = nan_max(q0, q1)
    d = outside + nan_min(q_max, 0.0)
    if want:
        is_out = outside > 1e-12
        inv = 1.0 / outside if is_out else 0.0
        f0 = q0 == q_max
        f1 = (q1 == q_max) and not f0
        f2 = (q2 == q_max) and not f0 and not f1
        g0 = p0 * inv if is_out else (1.0 if f0 else 0.0)
        g1 = p1 * inv if is_out else (1.0 if f1 else 0.0)
        g2 = p2 * inv if is_out else (1.0 if f2 else 0.0)
        if kind == 1:
            gx, gy, gz = g0 * sign(lx), g1 * sign(ly), g2 * sign(lz)
        else:
            on_axis = radial <= 1e-12
            safe = 1.0 / (1.0 if on_axis else radial)
            gx = g0 * (1.0 if on_axis else lx * safe)
            gy = g0 * ly * safe
            gz = g1 * sign(lz)
        for i in range(3):
            grad[i] = rotations[k, i, 0] * gx + rotations[k, i, 1] * gy + rotations[k, i, 2] * gz
    return d


@compiled
def _hinge(d, eps):
    """CHOMP's ε-smoothed cost and its derivative (chomp._hinge, one value)."""
    if d < 0.0:
        return -d + 0.5 * eps, -1.0
    if d < eps:
        return (d - eps) ** 2 / (2 * eps), (d - eps) / eps
    return 0.0, 0.0


@compiled
def _mark_near_spheres(near, b, link_centers, link_radius, link_start, link_members,
                       cluster_centers, cluster_radius, cluster_slack, cluster_start,
                       cluster_members, kinds, obstacle_centers, rotations, sizes, planes,
                       within, exact, lower, none):
    """Mark in ``near`` (S, K) the sphere–obstacle pairs of configuration ``b`` the broad
    phase measures (:func:`~toolbox.manipulation.scene.broad_phase.near_obstacles`); ``lower``
    (G, K) is room for the clusters' lower bounds, ``none`` an empty array."""
    n_k = kinds.shape[0]
    near[:, :] = False
    if exact:  # every cluster, against the smallest upper bound
        n_g = cluster_radius.shape[0]
        upper = np.inf
        for g in range(n_g):
            for k in range(n_k):
                d = _distance(cluster_centers[b, g, 0], cluster_centers[b, g, 1],
                              cluster_centers[b, g, 2], k, kinds, obstacle_centers, rotations,
                              sizes, planes, none)
                lower[g, k] = d - cluster_radius[g]
                upper = nan_min(upper, d + cluster_slack[g])
        threshold = nan_max(upper, within)
        for g in range(n_g):
            for k in range(n_k):
                if lower[g, k] <= threshold:
                    for m in range(cluster_start[g], cluster_start[g + 1]):
                        near[cluster_members[m], k] = True
        return
    for link in range(link_radius.shape[0]):  # each link's bounding sphere first
        for k in range(n_k):
            d = _distance(link_centers[b, link, 0], link_centers[b, link, 1],
                          link_centers[b, link, 2], k, kinds, obstacle_centers, rotations, sizes,
                          planes, none)
            if not d - link_radius[link] < within:
                continue
            for e in range(link_start[link], link_start[link + 1]):
                g = link_members[e]
                d = _distance(cluster_centers[b, g, 0], cluster_centers[b, g, 1],
                              cluster_centers[b, g, 2], k, kinds, obstacle_centers, rotations,
                              sizes, planes, none)
                if d - cluster_radius[g] < within:
                    for m in range(cluster_start[g], cluster_start[g + 1]):
                        near[cluster_members[m], k] = True


@compiled
def obstacle_term(centers, radius, link_centers, link_radius, link_start, link_members,
                  cluster_centers, cluster_radius, cluster_slack, cluster_start, cluster_members,
                  kinds, obstacle_centers, rotations, sizes, planes, eps, cap):
    """The obstacle hinge term at sphere centres (B, S, 3) with radii (S,): the gradient at
    each sphere (B, S, 3), the cost (B,) and the smallest clearance (B,) (capped at ``cap``
    when it is finite; NaN where a configuration's centres hold a NaN). Only the pairs the
    broad phase's bounding spheres (links' and clusters', centres (B, ·, 3)) cannot rule out
    are measured, in the dense order."""
    n_b, n_s = centers.shape[0], centers.shape[1]
    n_k = kinds.shape[0]
    exact = not cap < np.inf
    within = eps if exact else cap
    v = np.zeros((n_b, n_s, 3))
    cost = np.zeros(n_b)
    smallest = np.full(n_b, np.inf if exact else cap)
    near = np.zeros((n_s, n_k), dtype=np.bool_)
    grad, none, lower = np.empty(3), np.empty(0), np.empty((cluster_radius.shape[0], n_k))
    for b in range(n_b):
        _mark_near_spheres(near, b, link_centers, link_radius, link_start, link_members,
                           cluster_centers, cluster_radius, cluster_slack, cluster_start,
                           cluster_members, kinds, obstacle_centers, rotations, sizes, planes,
                           within, exact, lower, none)
        has_nan = False
        for s in range(n_s):
            x, y, z = centers[b, s, 0], centers[b, s, 1], centers[b, s, 2]
            if np.isnan(x) or np.isnan(y) or np.isnan(z):
                has_nan = True
            for k in range(n_k):
                if not near[s, k]:
                    continue
                d = _distance(x, y, z, k, kinds, obstacle_centers, rotations, sizes, planes,
                              grad) - radius[s]
                smallest[b] = nan_min(smallest[b], d)
                if d < eps:
                    c, dc = _hinge(d, eps)
                    for i in range(3):
                        v[b, s, i] += grad[i] * dc
                    cost[b] += c
        if has_nan:
            smallest[b] = NAN
    return v, cost, smallest


@compiled
def pair_term(centers, base_centers, first, second, radius_sum, group_centers, group_first,
              group_second, group_radius, group_slack, group_start, group_pairs, eps, cap):
    """The self-collision hinge term for sphere pairs (``first`` moving, ``second`` a moving
    sphere below S or a base sphere S + i at ``base_centers[i]``): the gradient at each moving
    sphere (B, S, 3), the cost (B,) and the smallest pair distance (B,) (capped at ``cap``
    when it is finite; NaN where a configuration's centres hold a NaN). Only the pairs whose
    cluster pair (clusters' centres (B, G, 3), radii) the broad phase cannot rule out are
    measured, in pair order; the forces on the first spheres are summed before those on the
    second, as the reference sums them."""
    n_b, n_s = centers.shape[0], centers.shape[1]
    n_p, n_q = first.shape[0], group_first.shape[0]
    exact = not cap < np.inf
    within = eps if exact else cap
    v = np.zeros((n_b, n_s, 3))
    cost = np.zeros(n_b)
    smallest = np.full(n_b, np.inf if exact else cap)
    push = np.zeros((n_p, 3))
    near = np.zeros(n_p, dtype=np.bool_)
    lower = np.empty(n_q)
    diff = np.empty(3)
    for b in range(n_b):
        has_nan = False
        for s in range(n_s):
            for i in range(3):
                if np.isnan(centers[b, s, i]):
                    has_nan = True
        upper = np.inf
        for q in range(n_q):
            a, c = group_first[q], group_second[q]
            x = group_centers[b, a, 0] - group_centers[b, c, 0]
            y = group_centers[b, a, 1] - group_centers[b, c, 1]
            z = group_centers[b, a, 2] - group_centers[b, c, 2]
            length = np.sqrt(x * x + y * y + z * z)
            lower[q] = length - (group_radius[a] + group_radius[c])
            upper = nan_min(upper, length + group_slack[q])
        threshold = nan_max(upper, within)
        near[:] = False
        for q in range(n_q):
            if (lower[q] <= threshold) if exact else (lower[q] < within):
                for m in range(group_start[q], group_start[q + 1]):
                    near[group_pairs[m]] = True
        for p in range(n_p):
            push[p, 0], push[p, 1], push[p, 2] = 0.0, 0.0, 0.0
            if not near[p]:
                continue
            a, c = first[p], second[p]
            for i in range(3):
                other = centers[b, c, i] if c < n_s else base_centers[c - n_s, i]
                diff[i] = centers[b, a, i] - other
            length = np.sqrt(diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2])
            d = length - radius_sum[p]
            smallest[b] = nan_min(smallest[b], d)
            if d < eps:
                h, dc = _hinge(d, eps)
                scale = max(1e-12, length)
                for i in range(3):
                    push[p, i] = diff[i] / scale * dc
                    v[b, a, i] += push[p, i]
                cost[b] += h
        for p in range(n_p):
            c = second[p]
            if near[p] and c < n_s:
                for i in range(3):
                    v[b, c, i] -= push[p, i]
        if has_nan:
            smallest[b] = NAN
    return v, cost, smallest


def packed_obstacles(obstacles: ObstacleSet) -> tuple[np.ndarray, ...]:
    """The obstacles as the kernels' arrays, column by column (kept on the set): kinds (K,),
    centres (K, 3), rotations R_WL (K, 3, 3), sizes (K, 3) and faces (K, m, 4), each padded."""
    packed = obstacles.__dict__.get("_kernel_arrays")
    if packed is not None:
        return packed
    n_k = len(obstacles)
    groups = (obstacles.yaw_boxes, obstacles.boxes, obstacles.cylinders, obstacles.spheres,
              obstacles.convexes)
    n_faces = max([1] + [g.planes.shape[1] for g in groups if g.planes is not None and len(g.columns)])
    centers, rotations = np.zeros((n_k, 3)), np.zeros((n_k, 3, 3))
    sizes, planes = np.zeros((n_k, 3)), np.zeros((n_k, n_faces, 4))
    for group in groups:
        if not len(group.columns):
            continue
        cols = group.columns
        centers[cols], rotations[cols] = group.centers, group.rotations
        sizes[cols, :group.sizes.shape[1]] = group.sizes
        if group.planes is not None:
            m = group.planes.shape[1]
            planes[cols, :m] = group.planes
            planes[cols, m:] = group.planes[:, :1]  # a repeated face changes no maximum
    packed = (np.asarray(obstacles.kind_of_column, dtype=np.int64), centers, rotations, sizes,
              planes)
    object.__setattr__(obstacles, "_kernel_arrays", packed)
    return packed


def obstacle_forces(kin: ArmKinematics, link_poses: np.ndarray, centers: np.ndarray,
                    obstacles: ObstacleSet, eps: float, cap_m: float | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`obstacle_term` for the arm's spheres at ``centers`` (B, S, 3), its link poses
    (B, n+1, 4, 4) there and an :class:`ObstacleSet`: (gradient at each sphere (B, S, 3), cost
    (B,), smallest clearance (B,); with ``cap_m`` the smaller of it and ``max(eps, cap_m)``)."""
    cap = np.inf if cap_m is None else max(eps, cap_m)
    centers = np.ascontiguousarray(centers, dtype=float)
    n_b = len(centers)
    if not len(obstacles) or not centers.shape[1] or not n_b:
        return np.zeros_like(centers), np.zeros(n_b), np.full(n_b, cap)
    clusters, bounds = arm_clusters(kin), link_bounds(kin)
    return obstacle_term(
        centers, np.asarray(kin.sphere_radius, dtype=float),
        chain_kernels.points(link_poses, bounds.link, bounds.center_L), bounds.radius,
        _ints(bounds.start), _ints(bounds.members),
        chain_kernels.points(link_poses, clusters.link, clusters.center_L), clusters.radius,
        clusters.slack, _ints(clusters.start), _ints(clusters.members),
        *packed_obstacles(obstacles), float(eps), float(cap))


def pair_forces(kin: ArmKinematics, link_poses: np.ndarray, centers: np.ndarray, pairs,
                eps: float, cap_m: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`pair_term` for :class:`~toolbox.manipulation.optimize.self_collision.SelfCollisionPairs`
    (the answer of ``self_forces``)."""
    n_b = len(centers)
    if not len(pairs) or not n_b:
        return np.zeros_like(centers), np.zeros(n_b), np.full(n_b, np.inf)
    cap = np.inf if cap_m is None else max(eps, cap_m)
    table = pair_table(kin, pairs)
    base = np.asarray(pairs.base_center_W, dtype=float).reshape(-1, 3)
    return pair_term(np.ascontiguousarray(centers, dtype=float), base, _ints(pairs.first),
                     _ints(pairs.second), np.asarray(pairs.radius_sum, dtype=float),
                     chain_kernels.points(link_poses, table.clusters.link,
                                          table.clusters.center_L),
                     _ints(table.first), _ints(table.second), table.clusters.radius,
                     table.slack, _ints(table.start), _ints(table.pairs), float(eps), float(cap))


def _ints(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=np.int64)


def single_cluster(points: np.ndarray) -> tuple[np.ndarray, ...]:
    """Broad-phase arrays that rule nothing out for one sphere at each of ``points`` (B, 3):
    one link and one cluster around it, of a radius far beyond any scene (for
    :func:`obstacle_term` on bare points)."""
    at = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 1, 3))
    big, zero, start = np.array([1e9]), np.array([0.0]), np.array([0, 1], dtype=np.int64)
    return at, at, big, start, start[:1], at, big, zero, start, start[:1]


def warm_up() -> None:
    """Compile the kernels, the chain's too (or load them from numba's cache), on a tiny
    problem."""
    chain_kernels.warm_up()
    at, *arrays = single_cluster(np.zeros((1, 3)))
    box = np.zeros((1, 3))
    obstacle_term(at, np.zeros(1), *arrays, np.zeros(1, dtype=np.int64), box,
                  np.eye(3)[None].copy(), box + 1.0, np.zeros((1, 1, 4)), 0.1, 0.2)
    one = np.zeros(1, dtype=np.int64)
    pair_term(np.zeros((1, 2, 3)), np.zeros((0, 3)), one, one + 1, np.ones(1),
              np.zeros((1, 2, 3)), one, one + 1, np.ones(2), np.zeros(1),
              np.array([0, 1], dtype=np.int64), one, 0.1, np.inf)


__all__ = ["obstacle_forces", "obstacle_term", "packed_obstacles", "pair_forces", "pair_term",
           "single_cluster", "warm_up"]
