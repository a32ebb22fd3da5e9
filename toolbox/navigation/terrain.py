"""Terrain maps: procedural generation from a seed and loading from PNG files.

A :class:`TerrainMap` holds, cell by cell, the overhead colour image (one pixel per cell),
the terrain class and the mobility cost per metre (``inf`` on lethal cells). The world frame
has x along the columns and y along the rows, in metres; cell ``(row, col)`` covers
``[col, col + 1) * cell_size_m`` by ``[row, row + 1) * cell_size_m``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage
from scipy.interpolate import CubicSpline

from toolbox.navigation.config import (
    BlobObstacles,
    ProceduralMap,
    RectangleObstacles,
    TerrainClass,
)
from toolbox.navigation.regimes import apply_regimes
from toolbox.navigation.map_files import TerrainMap
from toolbox.navigation.map_files import cost_from_classes


# --------------------------------------------------------------------------------------
# Procedural maps


def smooth_noise(rng: np.random.Generator, shape: tuple[int, int], sigma_cells: float) -> np.ndarray:
    """Zero-mean, unit-variance Gaussian-filtered white noise (periodic boundary)."""
    field = ndimage.gaussian_filter(rng.standard_normal(shape), sigma=max(sigma_cells, 0.3),
                                    mode="wrap")
    std = field.std()
    return (field - field.mean()) / (std if std > 0 else 1.0)


def _quantile_labels(field: np.ndarray, fractions: Sequence[float]) -> np.ndarray:
    """Cut ``field`` at quantiles so label j covers ``fractions[j]`` of the cells (low first)."""
    f = np.asarray(fractions, dtype=float)
    f = f / f.sum()
    order = np.argsort(field, axis=None, kind="stable")
    bounds = np.round(np.cumsum(f) * field.size).astype(np.intp)
    labels = np.empty(field.size, dtype=np.int16)
    start = 0
    for j, stop in enumerate(bounds):
        labels[order[start:stop]] = j
        start = stop
    labels[order[start:]] = len(f) - 1
    return labels.reshape(field.shape)


def _road_mask(rng: np.random.Generator, size: int, n_control: int, wiggle: float,
               width_cells: float) -> np.ndarray:
    """One smooth road from one map edge to another (cubic spline through jittered points)."""
    t = np.linspace(0.0, 1.0, n_control)
    if rng.random() < 0.5:  # left -> right
        a, b = np.array([0.0, rng.uniform(0, size)]), np.array([size, rng.uniform(0, size)])
    else:  # top -> bottom
        a, b = np.array([rng.uniform(0, size), 0.0]), np.array([rng.uniform(0, size), size])
    direction = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-direction[1], direction[0]])
    points = a + t[:, None] * (b - a)
    jitter = rng.normal(0.0, wiggle * size, n_control)
    jitter[[0, -1]] = 0.0
    points = points + jitter[:, None] * normal
    spline = CubicSpline(t, points, axis=0)
    dense = spline(np.linspace(0.0, 1.0, 8 * size))  # (col, row) in cells
    rows = np.clip(np.floor(dense[:, 1]).astype(np.intp), 0, size - 1)
    cols = np.clip(np.floor(dense[:, 0]).astype(np.intp), 0, size - 1)
    centre = np.zeros((size, size), dtype=bool)
    centre[rows, cols] = True
    return ndimage.distance_transform_edt(~centre) <= width_cells / 2.0


def _rectangle_mask(rng: np.random.Generator, size: int, side_min: float, side_max: float
                    ) -> np.ndarray:
    cx, cy = rng.uniform(0, size, 2)
    half = rng.uniform(side_min, side_max, 2) / 2.0
    angle = rng.uniform(0.0, np.pi)
    reach = int(np.ceil(np.hypot(*half))) + 1
    r0, r1 = max(int(cy) - reach, 0), min(int(cy) + reach + 1, size)
    c0, c1 = max(int(cx) - reach, 0), min(int(cx) + reach + 1, size)
    mask = np.zeros((size, size), dtype=bool)
    if r0 >= r1 or c0 >= c1:
        return mask
    rr, cc = np.mgrid[r0:r1, c0:c1]
    dx, dy = cc + 0.5 - cx, rr + 0.5 - cy
    u = np.cos(angle) * dx + np.sin(angle) * dy
    v = -np.sin(angle) * dx + np.cos(angle) * dy
    mask[r0:r1, c0:c1] = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
    return mask


def generate_class_map(config: ProceduralMap, class_names: Sequence[str],
                       rng: np.random.Generator) -> np.ndarray:
    """Class map (H, W) int16 of a procedural map: vegetation, blobs, roads, rectangles."""
    size, cell = config.size_cells, config.cell_size_m
    index = {name: i for i, name in enumerate(class_names)}
    veg = config.vegetation
    labels = _quantile_labels(smooth_noise(rng, (size, size), veg.feature_size_m / cell),
                              veg.fractions)
    class_map = np.asarray([index[n] for n in veg.classes], dtype=np.int16)[labels]
    for obstacle in config.obstacles:
        if isinstance(obstacle, BlobObstacles) and obstacle.area_fraction > 0:
            field = smooth_noise(rng, (size, size), obstacle.feature_size_m / cell)
            threshold = np.quantile(field, 1.0 - obstacle.area_fraction)
            class_map[field > threshold] = index[obstacle.terrain]
    road = np.zeros((size, size), dtype=bool)
    for _ in range(config.roads.count):
        road |= _road_mask(rng, size, config.roads.n_control_points,
                           config.roads.wiggle_fraction, config.roads.width_m / cell)
    if config.roads.count:
        class_map[road] = index[config.roads.terrain]
    for obstacle in config.obstacles:
        if isinstance(obstacle, RectangleObstacles):
            placed, attempts = 0, 0
            while placed < obstacle.count and attempts < 20 * obstacle.count:
                attempts += 1
                mask = _rectangle_mask(rng, size, obstacle.side_min_m / cell,
                                       obstacle.side_max_m / cell)
                if not mask.any() or (mask & road).any():
                    continue
                class_map[mask] = index[obstacle.terrain]
                placed += 1
    return class_map


def render_overhead(class_map: np.ndarray, classes: Sequence[TerrainClass], cell_size_m: float,
                    rng: np.random.Generator) -> np.ndarray:
    """Overhead colour image of a class map: base colour plus the class's texture."""
    shape = class_map.shape
    image = np.zeros(shape + (3,), dtype=np.float64)
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64)
    for j, terrain in enumerate(classes):
        mask = class_map == j
        if not mask.any():
            continue
        period = terrain.texture_period_m / cell_size_m
        if terrain.texture == "noise":
            texture = smooth_noise(rng, shape, period / 2.0)
        elif terrain.texture == "stripes":
            angle = rng.uniform(0.0, np.pi)
            phase = (cols * np.cos(angle) + rows * np.sin(angle)) / max(period, 1.0)
            texture = np.sin(2.0 * np.pi * phase)
        else:  # speckle: sparse bright dots
            density = min(1.0 / max(period, 1.0) ** 2, 0.5)
            texture = (rng.random(shape) < density) * 2.0 - 0.5
        colour = np.asarray(terrain.colour_rgb, dtype=np.float64)
        image[mask] = colour + terrain.texture_amplitude * texture[mask][:, None]
    image += rng.normal(0.0, 3.0, image.shape)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def generate_map(config: ProceduralMap, classes: Sequence[TerrainClass],
                 seed: np.random.SeedSequence) -> TerrainMap:
    """A procedural map, identical for an identical ``seed``."""
    class_seed, image_seed = seed.spawn(2)
    names = tuple(c.name for c in classes)
    class_map = generate_class_map(config, names, np.random.default_rng(class_seed))
    if config.regimes is not None:  # a third stream: the maps without regimes are unchanged
        class_map = apply_regimes(class_map, config.regimes, config.cell_size_m, names,
                                  np.random.default_rng(seed.spawn(1)[0]))
    overhead = render_overhead(class_map, classes, config.cell_size_m,
                               np.random.default_rng(image_seed))
    return TerrainMap(overhead_rgb=overhead, cost_per_m=cost_from_classes(class_map, classes),
                      class_map=class_map, class_names=names, cell_size_m=config.cell_size_m)


# --------------------------------------------------------------------------------------
# Maps from files


