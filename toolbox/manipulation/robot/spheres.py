"""Spheres that cover a collision shape: CHOMP's model of the arm.

CHOMP pushes spheres out of obstacles; the spheres only steer it, success is decided on the
model's real geometry (:mod:`toolbox.manipulation.judge.certify`). A spherized model's spheres are
taken as they are; other shapes are covered: a capsule or cylinder by spheres along its whole
axis, each inflated to reach the side halfway to its neighbours, a box by one sphere per cell of
a grid of near-cubic cells, a mesh or convex shape by the box that bounds its convex hull in
its principal axes. Every sphere set covers its shape (no point of the shape lies outside
the spheres' union). A test samples the surface of every collision shape of every shipped
robot and finds each point inside some sphere.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Sphere

#: spacing of the spheres along a capsule axis: a fraction of the radius, at least
#: ``MIN_SPHERE_SPACING_M`` (thin capsules get fewer, more inflated spheres)
SPHERE_SPACING = 0.9
MIN_SPHERE_SPACING_M = 0.04
#: a box is cut into cells no longer than this many times its smallest side (at least 1 cm)
BOX_CELL_RATIO = 1.0
MAX_SPHERES_PER_SHAPE = 64


def shape_spheres(shape, X_LG: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Spheres (centre in link frame, radius) covering ``shape`` posed in the link by ``X_LG``."""
    R, p = X_LG[:3, :3], X_LG[:3, 3]
    if isinstance(shape, Sphere):
        return [(p.copy(), shape.radius())]
    if isinstance(shape, (Capsule, Cylinder)):
        # centres along the whole axis (the end spheres cover a cylinder's rim and a capsule's
        # caps); each sphere reaches the side halfway to its neighbours
        radius, length = shape.radius(), shape.length()
        spacing = max(SPHERE_SPACING * radius, MIN_SPHERE_SPACING_M)
        n = max(int(np.ceil(length / spacing)) + 1, 1)
        ts = np.linspace(-length / 2, length / 2, n) if n > 1 else np.zeros(1)
        gap = length / (n - 1) if n > 1 else 0.0
        cover = float(np.sqrt(radius**2 + (0.5 * gap) ** 2))
        return [(p + R[:, 2] * t, cover) for t in ts]
    if isinstance(shape, Box):
        return box_spheres(np.array([shape.width(), shape.depth(), shape.height()]), R, p)
    if isinstance(shape, Ellipsoid):
        return box_spheres(2.0 * np.array([shape.a(), shape.b(), shape.c()]), R, p)
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()
        vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        return hull_spheres(vertices, R, p)
    raise ValueError(f"unsupported collision shape {type(shape).__name__} on the arm")


def box_spheres(size: np.ndarray, R: np.ndarray, p: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Spheres covering a box of full extents ``size`` (in its frame R, p): one per grid cell,
    each through the cell's corners."""
    size = np.maximum(np.asarray(size, dtype=float), 1e-6)
    cell = max(BOX_CELL_RATIO * float(size.min()), 0.01)
    counts = np.maximum(np.ceil(size / cell - 1e-9).astype(int), 1)
    while counts.prod() > MAX_SPHERES_PER_SHAPE:
        cell *= 1.25
        counts = np.maximum(np.ceil(size / cell - 1e-9).astype(int), 1)
    step = size / counts
    radius = 0.5 * float(np.linalg.norm(step))
    axes = [(-0.5 * size[i] + step[i] * (np.arange(counts[i]) + 0.5)) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return [(p + R @ g, radius) for g in grid]


def hull_spheres(vertices: np.ndarray, R: np.ndarray, p: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Spheres covering the box that bounds ``vertices`` (shape frame) in their principal axes."""
    centre = vertices.mean(axis=0)
    _, _, Vt = np.linalg.svd(vertices - centre, full_matrices=False)
    B = Vt.T  # principal axes as columns
    local = (vertices - centre) @ B
    lo, hi = local.min(axis=0), local.max(axis=0)
    mid = centre + B @ (0.5 * (lo + hi))
    return box_spheres(hi - lo, R @ B, p + R @ mid)


__all__ = ["box_spheres", "hull_spheres", "shape_spheres"]
