"""A broad phase for the arm's collision spheres: which sphere–obstacle and sphere–sphere
pairs can matter at a configuration, so that only those are measured.

The spheres that ride on one link keep their distances to one another. Neighbouring spheres
of a link are put in clusters of at most :data:`CLUSTER_SIZE`, each with a bounding sphere:
a centre ``C`` fixed in the link and a radius ``R`` that holds every member sphere. Every
signed distance used here (boxes, cylinders, spheres, the convex hulls' largest face distance)
changes by at most the distance its point moves, so a member sphere ``(c, r)`` has a
clearance ``d(c) − r`` within ``[d(C) − R, d(C) + |c − C| − r]``; between two clusters the
same holds for the centres' distance.

A pair is measured when its cluster pair's lower bound is at most ``within`` (every pair
closer than it is found: CHOMP's ε) or, when the smallest clearance at each configuration is
asked for exactly, at most that configuration's smallest upper bound. Otherwise the smallest
clearance is given only up to ``within`` (the smaller of it and ``within``), which is all a
comparison with a threshold up to ``within`` needs. Every value measured is the one the
dense computation gives, bit for bit, and the pairs come in the dense order (configuration,
sphere, obstacle; configuration, pair), so sums over them keep their bits too.

When only the sphere–obstacle pairs within ``within`` are asked for (CHOMP's case), each
link's clusters get one more bounding sphere around them all, tested first: a link far from
every obstacle is ruled out with one distance per obstacle instead of one per cluster.

On the MotionBenchMaker Panda the pairs measured are a few per cent of all pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.manipulation.robot.kinematics import ArmKinematics, points_on_links
from toolbox.manipulation.scene.obstacles import ObstacleSet, pair_signed_distance, signed_distance

#: the most spheres of one link a bounding sphere holds
CLUSTER_SIZE = 4
#: added to every bound, far above the rounding of a rigid offset's length (~1e-15 m)
_MARGIN_M = 1e-9


@dataclass(frozen=True, eq=False)
class Clusters:
    """Bounding spheres of clusters of one link's spheres (``link`` 0: spheres of the base)."""

    link: np.ndarray  # (G,) int
    center_L: np.ndarray  # (G, 3) in the link's frame
    radius: np.ndarray  # (G,) holds every member sphere (margin included)
    slack: np.ndarray  # (G,) the smallest |c − C| − r of its members (margin included)
    members: np.ndarray  # (S,) sphere indices, cluster by cluster, ascending inside one
    start: np.ndarray  # (G + 1,) cluster g's members are members[start[g]:start[g + 1]]
    cluster_of: np.ndarray  # (S,) int
    sphere_slack: np.ndarray  # (S,) |c − C| − r of each sphere in its own cluster

    def world_centers(self, link_poses: np.ndarray) -> np.ndarray:
        """The bounding spheres' centres in world, (B, G, 3)."""
        return points_on_links(link_poses, self.link, self.center_L)


def _split(indices: np.ndarray, centers: np.ndarray, size: int) -> list[np.ndarray]:
    """Halve along the widest axis until every part has at most ``size`` members."""
    if len(indices) <= size:
        return [np.sort(indices)]
    c = centers[indices]
    order = indices[np.argsort(c[:, np.argmax(c.max(axis=0) - c.min(axis=0))], kind="stable")]
    half = len(order) // 2
    return _split(order[:half], centers, size) + _split(order[half:], centers, size)


def make_clusters(link: np.ndarray, center_L: np.ndarray, radius: np.ndarray,
                  size: int = CLUSTER_SIZE) -> Clusters:
    """Clusters of the spheres (``link`` (S,), centres in their links' frames, radii)."""
    link, center_L, radius = np.asarray(link, int), np.asarray(center_L, float), np.asarray(radius, float)
    parts = [part for l in np.unique(link)
             for part in _split(np.nonzero(link == l)[0], center_L, size)]
    n = len(link)
    cluster_of, sphere_slack = np.zeros(n, dtype=int), np.zeros(n)
    centers, radii, slacks = [], [], []
    for g, part in enumerate(parts):
        c = center_L[part].mean(axis=0)
        offset = np.linalg.norm(center_L[part] - c, axis=1)
        cluster_of[part] = g
        sphere_slack[part] = offset - radius[part] + _MARGIN_M
        centers.append(c)
        radii.append((offset + radius[part]).max() + _MARGIN_M)
        slacks.append(sphere_slack[part].min())
    members = np.concatenate(parts) if parts else np.zeros(0, dtype=int)
    start = np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(int)
    return Clusters(np.array([link[p[0]] for p in parts], dtype=int).reshape(-1),
                    np.array(centers).reshape(-1, 3), np.array(radii), np.array(slacks),
                    members, start, cluster_of, sphere_slack)


def arm_clusters(kin: ArmKinematics) -> Clusters:
    """The clusters of the arm's moving spheres (kept on ``kin``, a frozen dataclass)."""
    clusters = kin.__dict__.get("_broad_phase_clusters")
    if clusters is None:
        clusters = make_clusters(kin.sphere_link, kin.sphere_center_L, kin.sphere_radius)
        object.__setattr__(kin, "_broad_phase_clusters", clusters)
    return clusters


def link_bounds(kin: ArmKinematics) -> Clusters:
    """One bounding sphere per link over its clusters' bounding spheres: its members are
    cluster indices (kept on ``kin``). A link of one cluster has that cluster's own sphere."""
    bounds = kin.__dict__.get("_broad_phase_link_bounds")
    if bounds is None:
        clusters = arm_clusters(kin)
        bounds = make_clusters(clusters.link, clusters.center_L, clusters.radius,
                               size=len(clusters.link))
        single = np.diff(bounds.start) == 1  # the cluster's own sphere, bit for bit
        one = bounds.members[bounds.start[:-1][single]]
        bounds.center_L[single], bounds.radius[single] = clusters.center_L[one], clusters.radius[one]
        object.__setattr__(kin, "_broad_phase_link_bounds", bounds)
    return bounds


def _near_clusters(kin: ArmKinematics, link_poses: np.ndarray, obstacles: ObstacleSet,
                   within: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (configuration, cluster, obstacle) triples whose cluster lower bound is below
    ``within``, as the dense test over every cluster finds them (in another order): each
    link's bounding sphere is tested first, and a link's clusters only where it is below
    ``within`` (a cluster's bound is never below its link's, so none is missed); a link of one
    cluster is its cluster, whose value this already is."""
    clusters, bounds = arm_clusters(kin), link_bounds(kin)
    d_link, _ = signed_distance(bounds.world_centers(link_poses), obstacles)  # (B, L, K)
    b, l, k = np.nonzero(d_link - bounds.radius[None, :, None] < within)
    single = (bounds.start[l + 1] - bounds.start[l]) == 1
    b1, g1, k1 = b[single], bounds.members[bounds.start[l[single]]], k[single]
    entry, g = _expand(bounds.start, bounds.members, l[~single])
    b, k = b[~single][entry], k[~single][entry]
    lower = (pair_signed_distance(clusters.world_centers(link_poses)[b, g], obstacles, k)
             - clusters.radius[g])
    near = lower < within
    return (np.concatenate([b1, b[near]]), np.concatenate([g1, g[near]]),
            np.concatenate([k1, k[near]]))


def with_base_centers(pairs, centers: np.ndarray) -> np.ndarray:
    """The moving spheres' centres (B, S, 3) followed by the base spheres' of the self-collision
    ``pairs``, (B, S + K, 3): the index space of ``pairs.first`` and ``pairs.second``."""
    if not len(pairs.base_center_W):
        return centers
    base = np.broadcast_to(pairs.base_center_W, (len(centers),) + pairs.base_center_W.shape)
    return np.concatenate([centers, base], axis=1)


def _expand(start: np.ndarray, items: np.ndarray, groups: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each entry of ``groups``, every item of its group: (the entry's position repeated,
    the items), from a group → items table (``items[start[g]:start[g + 1]]``)."""
    counts = start[groups + 1] - start[groups]
    entry = np.repeat(np.arange(len(groups)), counts)
    offset = np.arange(len(entry)) - np.repeat(np.cumsum(counts) - counts, counts)
    return entry, items[start[groups][entry] + offset]


def _smallest(values: np.ndarray, config: np.ndarray, centers: np.ndarray, within: float,
              exact: bool) -> np.ndarray:
    """The smallest value at each configuration (``config`` sorted), exact or capped at
    ``within`` (a configuration with no value measured has nothing below ``within``); NaN at
    a configuration whose sphere centres are not numbers, as the dense minimum gives."""
    n_configs = len(centers)
    if exact:  # a finite configuration always has a value measured: its smallest upper bound's
        out = np.full(n_configs, np.nan)
        measured = np.bincount(config, minlength=n_configs) > 0
        if measured.any():
            rows = np.nonzero(measured)[0]
            out[rows] = np.minimum.reduceat(values, np.searchsorted(config, rows))
    else:
        out = np.full(n_configs, float(within))
        np.minimum.at(out, config, values)
    out[np.isnan(centers).any(axis=(1, 2))] = np.nan
    return out


def near_obstacles(kin: ArmKinematics, link_poses: np.ndarray, centers: np.ndarray,
                   obstacles: ObstacleSet, within: float, exact_minimum: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sphere–obstacle pairs that may be within ``within`` (or, with ``exact_minimum``, hold a
    configuration's smallest clearance): (configuration, sphere, obstacle) indices in that
    order, each pair's clearance (signed distance less the sphere's radius) and the smallest
    clearance at every configuration (B,) (without ``exact_minimum``, the smaller of it and
    ``within``), what the dense computation gives. ``link_poses`` (B, n+1, 4, 4) and
    ``centers`` (B, S, 3) are the arm's at the configurations."""
    n_b, n_s = centers.shape[:2]
    n_k = len(obstacles)
    if n_k == 0 or n_s == 0 or n_b == 0:
        empty = np.zeros(0, dtype=int)
        return empty, empty, empty, np.zeros(0), np.full(n_b, np.inf if exact_minimum else within)
    clusters = arm_clusters(kin)
    if exact_minimum:
        d_cluster, _ = signed_distance(clusters.world_centers(link_poses), obstacles)  # (B, G, K)
        lower = d_cluster - clusters.radius[None, :, None]
        upper = (d_cluster + clusters.slack[None, :, None]).min(axis=(1, 2))
        b, g, k = np.nonzero(lower <= np.maximum(upper, within)[:, None, None])
    else:
        b, g, k = _near_clusters(kin, link_poses, obstacles, within)
    entry, s = _expand(clusters.start, clusters.members, g)
    b, k = b[entry], k[entry]
    order = np.argsort((b * n_s + s) * n_k + k, kind="stable")
    b, s, k = b[order], s[order], k[order]
    d = pair_signed_distance(centers[b, s], obstacles, k) - kin.sphere_radius[s]
    return b, s, k, d, _smallest(d, b, centers, within, exact_minimum)


@dataclass(frozen=True, eq=False)
class _PairTable:
    """Self-collision pairs grouped by the pair of clusters their spheres belong to."""

    kin: ArmKinematics  # the arm whose spheres the clusters bound
    clusters: Clusters  # of the moving and the base spheres (link 0), in with_base_centers order
    first: np.ndarray  # (Q,) cluster of each cluster pair's first spheres
    second: np.ndarray  # (Q,)
    slack: np.ndarray  # (Q,) the smallest sphere_slack sum of its pairs
    start: np.ndarray  # (Q + 1,)
    pairs: np.ndarray  # (P,) pair indices, cluster pair by cluster pair, ascending inside one


def _pair_table(kin: ArmKinematics, pairs) -> _PairTable:
    link = np.concatenate([kin.sphere_link, np.zeros(len(kin.base_sphere_radius), dtype=int)])
    center_L = np.vstack([kin.sphere_center_L, kin.base_sphere_center_L0.reshape(-1, 3)])
    radius = np.concatenate([kin.sphere_radius, kin.base_sphere_radius])
    clusters = make_clusters(link, center_L, radius)
    a, c = clusters.cluster_of[pairs.first], clusters.cluster_of[pairs.second]
    n_g = len(clusters.link)
    keys, inverse = np.unique(a * n_g + c, return_inverse=True)
    order = np.argsort(inverse, kind="stable")
    counts = np.bincount(inverse, minlength=len(keys))
    slack = clusters.sphere_slack[pairs.first] + clusters.sphere_slack[pairs.second]
    group_slack = np.full(len(keys), np.inf)
    np.minimum.at(group_slack, inverse, slack)
    return _PairTable(kin, clusters, keys // n_g, keys % n_g, group_slack,
                      np.concatenate([[0], np.cumsum(counts)]).astype(int), order)


def pair_table(kin: ArmKinematics, pairs) -> _PairTable:
    """The ``pairs`` grouped by cluster pair, for ``kin``'s spheres (kept on ``pairs``)."""
    table = pairs.__dict__.get("_broad_phase_table")
    if table is None or table.kin is not kin:  # built for this arm's spheres
        table = _pair_table(kin, pairs)
        object.__setattr__(pairs, "_broad_phase_table", table)
    return table


def near_pairs(kin: ArmKinematics, pairs, link_poses: np.ndarray, centers: np.ndarray,
               within: float, exact_minimum: bool = True
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Self-collision pairs (:class:`~toolbox.manipulation.optimize.self_collision.SelfCollisionPairs`)
    that may be within ``within`` (or, with ``exact_minimum``, hold a configuration's smallest
    pair distance): (configuration, pair) indices in that order, each one's offset from the
    second sphere's centre to the first's (M, 3), its length (M,) and signed distance (M,),
    and the smallest pair distance at every configuration (B,) (without ``exact_minimum``,
    the smaller of it and ``within``), what the dense computation gives."""
    n_b = len(centers)
    n_p = len(pairs)
    if n_p == 0 or n_b == 0:
        empty = np.zeros(0, dtype=int)
        return (empty, empty, np.zeros((0, 3)), np.zeros(0), np.zeros(0),
                np.full(n_b, np.inf if exact_minimum else within))
    table = pair_table(kin, pairs)
    world = table.clusters.world_centers(link_poses)  # (B, G, 3)
    between = world[:, table.first] - world[:, table.second]
    length_c = np.sqrt(np.einsum("bqi,bqi->bq", between, between))
    lower = length_c - (table.clusters.radius[table.first] + table.clusters.radius[table.second])
    if exact_minimum:
        upper = (length_c + table.slack).min(axis=1)
        b, q = np.nonzero(lower <= np.maximum(upper, within)[:, None])
    else:
        b, q = np.nonzero(lower < within)
    entry, p = _expand(table.start, table.pairs, q)
    b = b[entry]
    order = np.argsort(b * n_p + p, kind="stable")
    b, p = b[order], p[order]
    every = with_base_centers(pairs, centers)
    diff = every[b, pairs.first[p]] - every[b, pairs.second[p]]
    length = np.sqrt(np.einsum("mi,mi->m", diff, diff))
    d = length - pairs.radius_sum[p]
    return b, p, diff, length, d, _smallest(d, b, centers, within, exact_minimum)


__all__ = ["CLUSTER_SIZE", "Clusters", "arm_clusters", "link_bounds", "make_clusters",
           "near_obstacles", "near_pairs", "pair_table", "with_base_centers"]
