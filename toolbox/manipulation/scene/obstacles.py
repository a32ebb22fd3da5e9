"""The signed distance from points to obstacles (boxes, cylinders, spheres: exact; convex
meshes: exact inside, a lower bound outside beyond their edges; numpy).

CHOMP and the features ask for the distance from many points to every obstacle at once:
:func:`signed_distance` does it in one vectorized call per shape, with the gradient if asked,
and :func:`signed_distance_gradient` gives the gradient for chosen point–obstacle pairs.

Boxes given by ``yaw_rad`` alone keep their own code path, bit for bit the one scenes have
always used (the committed study results depend on its floating point); boxes with a
quaternion, cylinders and spheres take the general path. Column ``k`` of every answer is
obstacle ``k`` of the input, whatever its shape. Where a direction is undefined (the centre of
a sphere, the axis of a cylinder, a tie between faces) the gradient takes the first local axis,
positive side: always a unit vector, never NaN.

The shapes themselves (:class:`Box`, :class:`Cylinder`, :class:`Sphere`, :func:`from_dict`,
:func:`obstacles_to_sdf`) live in :mod:`toolbox.manipulation.scene.shapes` and are re-exported here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from toolbox.manipulation.scene.shapes import (
    SHAPES,
    Box,
    Convex,
    Cylinder,
    Obstacle,
    Sphere,
    from_dict,
    obstacles_to_sdf,
    quaternion_to_rotation,
    yaw_rotation,
)


@dataclass(frozen=True, eq=False)
class _Group:
    """Obstacles of one kind stacked into arrays; ``columns`` places them in the full set."""

    columns: np.ndarray  # (k,) int
    centers: np.ndarray  # (k, 3)
    sizes: np.ndarray  # (k, 3) box half sizes | (k, 2) cylinder radius, half length | (k, 1)
    rotations: np.ndarray  # (k, 3, 3), R_WL (yaw boxes keep cos and sin: [:, 0, 0], [:, 1, 0])
    planes: np.ndarray | None = None  # convex: (k, m, 4) faces (n, b) in the local frame, padded

    @staticmethod
    def stack(obstacles: Sequence[Obstacle], columns: list[int], sizes, n_sizes: int,
              rotations, planes=None) -> _Group:
        return _Group(np.array(columns, dtype=int).reshape(-1),
                      np.array([obstacles[k].center_m for k in columns], dtype=float).reshape(-1, 3),
                      np.array(sizes, dtype=float).reshape(len(columns), n_sizes),
                      np.array(rotations, dtype=float).reshape(-1, 3, 3), planes)


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Obstacles stacked into arrays for vectorized queries; column ``k`` is obstacle ``k``."""

    obstacles: tuple[Obstacle, ...]
    yaw_boxes: _Group
    boxes: _Group
    cylinders: _Group
    spheres: _Group
    convexes: _Group
    kind_of_column: np.ndarray = field(repr=False)  # (K,) 0 yaw box, 1 box, 2 cylinder, 3 sphere, 4 convex
    row_in_kind: np.ndarray = field(repr=False)  # (K,) the obstacle's row in its group

    @staticmethod
    def from_obstacles(obstacles: Sequence[Obstacle]) -> ObstacleSet:
        obstacles = tuple(obstacles)
        kinds = []
        for k, obstacle in enumerate(obstacles):
            if not isinstance(obstacle, (Box, Cylinder, Sphere, Convex)):
                raise ValueError(f"Obstacle {k} must be a Box, Cylinder, Sphere or Convex of "
                                 f"toolbox.manipulation.scene.obstacles. Got {type(obstacle).__name__}.")
            kinds.append(0 if isinstance(obstacle, Box) and obstacle.is_yaw_only else
                         1 if isinstance(obstacle, Box) else 2 if isinstance(obstacle, Cylinder)
                         else 3 if isinstance(obstacle, Sphere) else 4)
        cols = [[k for k, kind in enumerate(kinds) if kind == g] for g in range(5)]
        rows = np.zeros(len(obstacles), dtype=int)
        for members in cols:
            rows[members] = np.arange(len(members))
        yawed, turned, cyl, sph, cvx = ([obstacles[k] for k in members] for members in cols)
        stack = _Group.stack
        return ObstacleSet(
            obstacles,
            stack(obstacles, cols[0], [0.5 * np.array(b.size_m, dtype=float) for b in yawed], 3,
                  yaw_rotation(np.array([b.yaw_rad for b in yawed], dtype=float))),
            stack(obstacles, cols[1], [0.5 * np.array(b.size_m, dtype=float) for b in turned], 3,
                  [b.rotation() for b in turned]),
            stack(obstacles, cols[2], [(c.radius_m, 0.5 * c.length_m) for c in cyl], 2,
                  [c.rotation() for c in cyl]),
            stack(obstacles, cols[3], [s.radius_m for s in sph], 1, [np.eye(3)] * len(sph)),
            stack(obstacles, cols[4], [0.0] * len(cvx), 1, [c.rotation() for c in cvx],
                  _padded_planes([c.halfspaces() for c in cvx])),
            np.array(kinds, dtype=int), rows)

    def __len__(self) -> int:
        return len(self.obstacles)

    @property
    def all_yaw_boxes(self) -> bool:
        return len(self.yaw_boxes.columns) == len(self.obstacles)


def _yaw_box_parts(rx, ry, rz, cos, sin, sizes):
    """boxes.py's expressions on offsets from the centres and the boxes' columns, broadcast:
    (local x, y, the face distances, their positive parts, the outside distance, the largest
    face distance, the signed distance)."""
    lx = cos * rx + sin * ry
    ly = cos * ry - sin * rx
    qx = np.abs(lx) - sizes[..., 0]
    qy = np.abs(ly) - sizes[..., 1]
    qz = np.abs(rz) - sizes[..., 2]
    px, py, pz = np.maximum(qx, 0.0), np.maximum(qy, 0.0), np.maximum(qz, 0.0)
    outside = np.sqrt(px * px + py * py + pz * pz)
    q_max = np.maximum(np.maximum(qx, qy), qz)
    return lx, ly, (qx, qy, qz), (px, py, pz), outside, q_max, outside + np.minimum(q_max, 0.0)


def _yaw_box_distance(flat: np.ndarray, group: _Group, with_gradient: bool):
    """The legacy path (boxes.py's expressions, kept verbatim for bit-identity)."""
    cos, sin = group.rotations[:, 0, 0], group.rotations[:, 1, 0]
    rx = flat[:, 0:1] - group.centers[:, 0]
    ry = flat[:, 1:2] - group.centers[:, 1]
    rz = flat[:, 2:3] - group.centers[:, 2]
    lx, ly, (qx, qy, qz), (px, py, pz), outside, q_max, d = _yaw_box_parts(
        rx, ry, rz, cos, sin, group.sizes)
    if not with_gradient:
        return d, None
    # the side of a zero coordinate is +, as in the sparse gradient (boxes.py used np.sign,
    # a zero vector at points inside on a box's mid-plane; values elsewhere are unchanged)
    sx, sy, sz = (np.where(v >= 0.0, 1.0, -1.0) for v in (lx, ly, rz))
    is_out = outside > 1e-12
    inv = np.where(is_out, 1.0 / np.where(is_out, outside, 1.0), 0.0)
    gx = np.where(is_out, px * inv, (qx == q_max)) * sx
    gy = np.where(is_out, py * inv, (qy == q_max) & (qx != q_max)) * sy
    gz = np.where(is_out, pz * inv, (qz == q_max) & (qx != q_max) & (qy != q_max)) * sz
    grad = np.empty(flat.shape[:1] + (len(group.columns), 3))
    grad[..., 0] = cos * gx - sin * gy
    grad[..., 1] = sin * gx + cos * gy
    grad[..., 2] = gz
    return d, grad


def _yaw_box_gradient(points: np.ndarray, group: _Group, rows: np.ndarray) -> np.ndarray:
    """The legacy sparse gradient (boxes.py's expressions, kept verbatim for bit-identity)."""
    c = group.centers[rows]
    h = group.sizes[rows]
    cos, sin = group.rotations[rows, 0, 0], group.rotations[rows, 1, 0]
    r = points - c
    lx = cos * r[:, 0] + sin * r[:, 1]
    ly = cos * r[:, 1] - sin * r[:, 0]
    local = np.stack([lx, ly, r[:, 2]], axis=1)
    q = np.abs(local) - h
    pos = np.maximum(q, 0.0)
    outside = np.sqrt(np.sum(pos * pos, axis=1))
    is_out = outside > 1e-12
    g_out = pos / np.where(is_out, outside, 1.0)[:, None]
    g_in = np.zeros_like(q)
    g_in[np.arange(len(q)), np.argmax(q, axis=1)] = 1.0
    g = np.where(is_out[:, None], g_out, g_in) * np.where(local >= 0.0, 1.0, -1.0)
    out = np.empty_like(g)
    out[:, 0] = cos * g[:, 0] - sin * g[:, 1]
    out[:, 1] = sin * g[:, 0] + cos * g[:, 1]
    out[:, 2] = g[:, 2]
    return out


def _padded_planes(planes: list[np.ndarray]) -> np.ndarray:
    """Face lists of several hulls as one (k, m, 4) array, short lists padded with their own
    first face (a repeated face changes no maximum)."""
    m = max((len(p) for p in planes), default=1)
    return np.array([np.vstack([p, np.repeat(p[:1], m - len(p), axis=0)]) for p in planes]
                    ).reshape(len(planes), m, 4)


def _convex_distance(offsets: np.ndarray, rot: np.ndarray, planes: np.ndarray,
                     with_gradient: bool):
    """Signed distance of points at ``offsets`` (..., 3) from the centres to convex hulls with
    ``rot`` (..., 3, 3) and ``planes`` (..., m, 4), broadcast: the largest face distance
    ``max_i n_i·p + b_i``. Inside (and wherever the nearest point lies on a face) this is the
    exact distance; outside beyond an edge or a corner it is only a lower bound (far below
    the true distance off a sharp tip); the gradient is the world normal of that face."""
    local = np.einsum("...ji,...j->...i", rot, offsets)  # R_WL^T r
    face = np.einsum("...mi,...i->...m", planes[..., :3], local) + planes[..., 3]
    best = np.argmax(face, axis=-1)
    d = np.take_along_axis(face, best[..., None], axis=-1)[..., 0]
    if not with_gradient:
        return d, None
    normals = np.broadcast_to(planes[..., :3], best.shape + planes.shape[-2:-1] + (3,))
    normal = np.take_along_axis(normals, best[..., None, None], axis=-2)[..., 0, :]
    return d, np.einsum("...ij,...j->...i", rot, normal)


def _general_distance(rx, ry, rz, rot: np.ndarray, sizes: np.ndarray, kind: int,
                      with_gradient: bool):
    """Distance (and world gradient, (..., 3)) for offsets ``rx, ry, rz`` from the centres,
    with ``rot`` (..., 3, 3) and ``sizes`` (..., s) broadcast against them; kind 1 box,
    2 cylinder, 3 sphere. Inside, the first of tied faces wins (the radial one first)."""
    if kind == 3:
        norm = np.sqrt(rx * rx + ry * ry + rz * rz)
        d = norm - sizes[..., 0]
        if not with_gradient:
            return d, None
        at_centre = norm <= 1e-12
        inv = 1.0 / np.where(at_centre, 1.0, norm)
        return d, np.stack([np.where(at_centre, 1.0, rx * inv), ry * inv, rz * inv], axis=-1)
    r = [rx, ry, rz]
    lx, ly, lz = (r[0] * rot[..., 0, j] + r[1] * rot[..., 1, j] + r[2] * rot[..., 2, j]
                  for j in range(3))  # R_WL^T r
    if kind == 1:
        q = [np.abs(lx) - sizes[..., 0], np.abs(ly) - sizes[..., 1], np.abs(lz) - sizes[..., 2]]
    else:
        radial = np.sqrt(lx * lx + ly * ly)
        q = [radial - sizes[..., 0], np.abs(lz) - sizes[..., 1]]
    pos = [np.maximum(v, 0.0) for v in q]
    outside = np.sqrt(sum(v * v for v in pos))
    q_max = q[0]
    for v in q[1:]:
        q_max = np.maximum(q_max, v)
    d = outside + np.minimum(q_max, 0.0)
    if not with_gradient:
        return d, None
    is_out = outside > 1e-12
    inv = np.where(is_out, 1.0 / np.where(is_out, outside, 1.0), 0.0)
    g, taken = [], np.zeros(np.shape(q_max), dtype=bool)
    for pos_i, q_i in zip(pos, q):
        face = (q_i == q_max) & ~taken
        taken |= face
        g.append(np.where(is_out, pos_i * inv, face))
    if kind == 1:
        gx, gy, gz = (g_i * np.where(l_i >= 0.0, 1.0, -1.0) for g_i, l_i in zip(g, (lx, ly, lz)))
    else:
        on_axis = radial <= 1e-12
        safe = 1.0 / np.where(on_axis, 1.0, radial)
        gx = g[0] * np.where(on_axis, 1.0, lx * safe)
        gy = g[0] * ly * safe
        gz = g[1] * np.where(lz >= 0.0, 1.0, -1.0)
    return d, np.stack([rot[..., i, 0] * gx + rot[..., i, 1] * gy + rot[..., i, 2] * gz
                        for i in range(3)], axis=-1)


def _general_distance_only(flat: np.ndarray, group: _Group, kind: int) -> np.ndarray:
    """:func:`_general_distance` without the gradient, bit for bit, from points ``flat``
    (n, 3): the same operations in the same order, done in place on (k, n) buffers and
    returned as an (n, k) view (this is CHOMP's and the features' hot path; the expressions
    allocate a temporary per operation, and an (n, k) layout runs numpy's inner loops over
    only k obstacles). Every operation is elementwise, so the layout changes no bit."""
    if kind == 3:
        return _general_distance(*(flat[:, i:i + 1] - group.centers[:, i] for i in range(3)),
                                 group.rotations, group.sizes, kind, False)[0]
    points = flat.T
    r = [points[i][None, :] - group.centers[:, i, None] for i in range(3)]
    rot, sizes = group.rotations[..., None], group.sizes[..., None]
    local, term = [], np.empty_like(r[0])
    for j in range(3):  # R_WL^T r, summed as (r0 R0j + r1 R1j) + r2 R2j
        lj = r[0] * rot[:, 0, j]
        lj += np.multiply(r[1], rot[:, 1, j], out=term)
        lj += np.multiply(r[2], rot[:, 2, j], out=term)
        local.append(lj)
    if kind == 1:
        q = [np.subtract(np.abs(lj, out=lj), sizes[:, j], out=lj) for j, lj in enumerate(local)]
    else:
        radial = np.multiply(local[0], local[0], out=r[0])
        radial += np.multiply(local[1], local[1], out=term)
        np.sqrt(radial, out=radial)
        q = [np.subtract(radial, sizes[:, 0], out=radial),
             np.subtract(np.abs(local[2], out=local[2]), sizes[:, 1], out=local[2])]
    q_max = q[0].copy()
    for v in q[1:]:
        np.maximum(q_max, v, out=q_max)
    outside = None
    for v in q:  # sqrt of the sum of squares of the positive parts, summed in order
        np.maximum(v, 0.0, out=v)
        np.multiply(v, v, out=v)
        if outside is None:
            outside = v
        else:
            outside += v
    np.sqrt(outside, out=outside)
    outside += np.minimum(q_max, 0.0, out=q_max)
    return outside.T


def signed_distance(
    points: np.ndarray, obstacles: ObstacleSet, with_gradient: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """Signed distance from every point to every obstacle (negative inside).

    ``points``: (..., 3). Returns ``d`` of shape (..., K) and, if asked, its gradient with
    respect to the point, (..., K, 3), unit vectors. Exact for every shape; inside a box or a
    cylinder the distance is the largest (least negative) face distance.
    """
    p = np.asarray(points, dtype=float)
    lead, n_obstacles = p.shape[:-1], len(obstacles)
    flat = p.reshape(-1, 3)
    if obstacles.all_yaw_boxes:
        d, grad = _yaw_box_distance(flat, obstacles.yaw_boxes, with_gradient)
        return d.reshape(*lead, n_obstacles), (
            None if grad is None else grad.reshape(*lead, n_obstacles, 3))
    d = np.empty((len(flat), n_obstacles))
    grad = np.empty((len(flat), n_obstacles, 3)) if with_gradient else None
    for kind, group in enumerate(_groups(obstacles)):
        if not len(group.columns):
            continue
        if kind == 0:
            d_k, g_k = _yaw_box_distance(flat, group, with_gradient)
        elif kind == 4:
            d_k, g_k = _convex_distance(flat[:, None, :] - group.centers, group.rotations,
                                        group.planes, with_gradient)
        elif not with_gradient:
            d_k, g_k = _general_distance_only(flat, group, kind), None
        else:
            d_k, g_k = _general_distance(*(flat[:, i:i + 1] - group.centers[:, i] for i in range(3)),
                                         group.rotations, group.sizes, kind, with_gradient)
        d[:, group.columns] = d_k
        if with_gradient:
            grad[:, group.columns] = g_k
    return d.reshape(*lead, n_obstacles), (
        None if grad is None else grad.reshape(*lead, n_obstacles, 3))


def _yaw_box_pair_distance(points: np.ndarray, group: _Group, rows: np.ndarray) -> np.ndarray:
    """:func:`_yaw_box_distance` of ``points[m]`` to box ``rows[m]`` alone, bit for bit."""
    return _yaw_box_parts(*(points[:, i] - group.centers[rows, i] for i in range(3)),
                          group.rotations[rows, 0, 0], group.rotations[rows, 1, 0],
                          group.sizes[rows])[-1]


def _per_pair(points: np.ndarray, obstacles: ObstacleSet, index: np.ndarray,
              with_gradient: bool) -> np.ndarray:
    """The distance (M,) or its gradient (M, 3) of ``points[m]`` to obstacle ``index[m]``."""
    points = np.asarray(points, dtype=float)
    index = np.asarray(index, dtype=int)
    yaw_box = _yaw_box_gradient if with_gradient else _yaw_box_pair_distance
    if obstacles.all_yaw_boxes:
        return yaw_box(points, obstacles.yaw_boxes, index)
    out = np.empty((len(index), 3) if with_gradient else len(index))
    kinds, rows = obstacles.kind_of_column[index], obstacles.row_in_kind[index]
    part = 1 if with_gradient else 0
    for kind, group in enumerate(_groups(obstacles)):
        mask = kinds == kind
        if not mask.any():
            continue
        r = rows[mask]
        if kind == 0:
            out[mask] = yaw_box(points[mask], group, r)
        elif kind == 4:  # laid out as the dense call's (point, obstacle) pairs
            offset = points[mask][:, None, :] - group.centers[r][:, None, :]
            out[mask] = _convex_distance(offset, group.rotations[r][:, None],
                                         group.planes[r][:, None], with_gradient)[part][:, 0]
        else:
            offset = points[mask] - group.centers[r]
            out[mask] = _general_distance(offset[:, 0], offset[:, 1], offset[:, 2],
                                          group.rotations[r], group.sizes[r], kind,
                                          with_gradient)[part]
    return out


def pair_signed_distance(points: np.ndarray, obstacles: ObstacleSet,
                         index: np.ndarray) -> np.ndarray:
    """Signed distance of ``points[m]`` to obstacle ``index[m]`` alone, (M,): the value
    :func:`signed_distance` gives for that point and obstacle, bit for bit (every shape's
    expressions are elementwise; the pairs' columns are gathered instead of broadcast).

    For sparse use: a broad phase (:mod:`toolbox.manipulation.scene.broad_phase`) asks only for the
    sphere–obstacle pairs its bounds cannot rule out.
    """
    return _per_pair(points, obstacles, index, False)


def signed_distance_gradient(points: np.ndarray, obstacles: ObstacleSet,
                             index: np.ndarray) -> np.ndarray:
    """Gradient of the signed distance of ``points[m]`` to obstacle ``index[m]``, (M, 3).

    For sparse use: CHOMP only needs it for the sphere–obstacle pairs within its margin.
    """
    return _per_pair(points, obstacles, index, True)


def _groups(obstacles: ObstacleSet) -> tuple[_Group, ...]:
    return (obstacles.yaw_boxes, obstacles.boxes, obstacles.cylinders, obstacles.spheres,
            obstacles.convexes)


__all__ = ["SHAPES", "Box", "Convex", "Cylinder", "Obstacle", "ObstacleSet", "Sphere", "from_dict",
           "obstacles_to_sdf", "pair_signed_distance", "quaternion_to_rotation",
           "signed_distance", "signed_distance_gradient"]
