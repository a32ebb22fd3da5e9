"""The rover's path library and the vectorized cost of paths from a pose.

The mother set holds fixed-length paths in the rover frame (x ahead, y left) from curvature
ramps ``kappa(s) = k0 + (k1 - k0) s / L``, ``(k0, k1)`` on a ``levels x levels`` grid in
``[-kappa_max, kappa_max]``: the diagonal is the constant-curvature arcs, the rest vary
linearly. Each path is sampled at cell resolution (arc-length step = ``cell_size_m``),
sample 0 at the rover. Path i means the same motion in every state, so "which path" carries
information across states.

:class:`PathCoster` costs N paths from a pose at once: rotate and translate the precomputed
offsets, look the cells up in a padded cost map (lethal and off-map cells are ``inf``),
integrate the cost per metre along the path, and add the cost-to-go at its end. A path that
enters the goal disc is charged only up to that sample, with cost-to-go 0 there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.navigation.config import LibraryConfig
from toolbox.navigation.map_files import TerrainMap


@dataclass(frozen=True)
class PathLibrary:
    points_m: np.ndarray
    """(P, S + 1, 2) rover-frame samples; ``points_m[:, 0]`` is the origin."""
    headings_rad: np.ndarray
    """(P, S + 1) heading along each path, relative to the rover's."""
    curvatures_per_m: np.ndarray
    """(P, 2) start and end curvature of each path."""
    step_m: float

    @property
    def n_paths(self) -> int:
        return self.points_m.shape[0]

    @property
    def n_steps(self) -> int:
        return self.points_m.shape[1] - 1

    def ids(self) -> list[str]:
        return [f"path{i:04d}" for i in range(self.n_paths)]

    def world_points(self, pose: np.ndarray, indices: np.ndarray | None = None) -> np.ndarray:
        """(N, S + 1, 2) world samples of the given paths from pose (x, y, heading)."""
        pts = self.points_m if indices is None else self.points_m[np.asarray(indices)]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        x = pose[0] + c * pts[..., 0] - s * pts[..., 1]
        y = pose[1] + s * pts[..., 0] + c * pts[..., 1]
        return np.stack([x, y], axis=-1)


def build_library(config: LibraryConfig, cell_size_m: float, substeps: int = 16) -> PathLibrary:
    """The mother set, sampled every ``cell_size_m`` of arc length."""
    n_steps = max(int(round(config.length_m / cell_size_m)), 2)
    length = n_steps * cell_size_m
    levels = np.linspace(-config.max_curvature_per_m, config.max_curvature_per_m,
                         config.n_curvature_levels)
    k0, k1 = (g.ravel() for g in np.meshgrid(levels, levels, indexing="ij"))
    s = np.linspace(0.0, length, n_steps * substeps + 1)
    heading = k0[:, None] * s + (k1 - k0)[:, None] * s**2 / (2.0 * length)
    ds = s[1] - s[0]
    # trapezoid integration of (cos, sin) of the heading on the fine grid
    dx = 0.5 * (np.cos(heading[:, 1:]) + np.cos(heading[:, :-1])) * ds
    dy = 0.5 * (np.sin(heading[:, 1:]) + np.sin(heading[:, :-1])) * ds
    x = np.concatenate([np.zeros((len(k0), 1)), np.cumsum(dx, axis=1)], axis=1)
    y = np.concatenate([np.zeros((len(k0), 1)), np.cumsum(dy, axis=1)], axis=1)
    keep = slice(None, None, substeps)
    return PathLibrary(points_m=np.stack([x[:, keep], y[:, keep]], axis=-1),
                       headings_rad=heading[:, keep].copy(),
                       curvatures_per_m=np.stack([k0, k1], axis=1), step_m=cell_size_m)


@dataclass(frozen=True)
class GoalField:
    """Cost-to-go of one goal on one map, padded like :class:`PathCoster`'s cost map."""

    goal_xy_m: np.ndarray
    radius_m: float
    cost_to_go: np.ndarray
    """(H, W) unpadded; inf where the goal cannot be reached."""
    padded: np.ndarray
    descent_padded: np.ndarray | None = None
    """Padded heading (rad) in which the cost-to-go falls fastest, or None (no heading term)."""
    heading_weight_padded: np.ndarray | None = None
    """Padded cost of ending a path facing straight away from ``descent_padded``."""


@dataclass(frozen=True)
class PathCosts:
    cost: np.ndarray
    """(N,) integral along the path (up to the goal crossing) + cost-to-go at its end; inf
    when lethal."""
    integral: np.ndarray
    """(N,) cost map integrated along the charged part of the path."""
    lethal: np.ndarray
    """(N,) the charged part crosses a lethal or off-map cell, or ends unreachable."""
    goal_sample: np.ndarray
    """(N,) index of the first sample inside the goal disc, or -1."""
    points_m: np.ndarray
    """(N, S + 1, 2) world samples."""
    step_costs: np.ndarray
    """(N, S) cost of each segment (sample k-1 -> k), inf on lethal cells."""


class PathCoster:
    """Costs library paths from poses on one map (padded lookups, no bounds checks)."""

    def __init__(self, library: PathLibrary, terrain: TerrainMap) -> None:
        if abs(library.step_m - terrain.cell_size_m) > 1e-12:
            raise ValueError("the library must be sampled at the map's cell size")
        self.library = library
        self.terrain = terrain
        reach = np.abs(library.points_m).max()
        self.pad = int(np.ceil(reach / terrain.cell_size_m)) + 2
        self.cost_padded = np.pad(terrain.cost_per_m, self.pad, constant_values=np.inf)
        self.inv_cell = 1.0 / terrain.cell_size_m

    def goal_field(self, goal_xy_m: np.ndarray, radius_m: float, cost_to_go: np.ndarray,
                   heading_penalty_m: float = 0.0) -> GoalField:
        """Cost-to-go of a goal, padded; ``heading_penalty_m > 0`` adds the heading term:
        a path ending at angle d from the descent direction pays
        ``heading_penalty_m * cost_per_m(end) * (1 - cos d) / 2`` on top of the cost-to-go."""
        descent = weight = None
        if heading_penalty_m > 0:
            heading = descent_headings(cost_to_go)
            w = heading_penalty_m * np.where(np.isfinite(self.terrain.cost_per_m),
                                             self.terrain.cost_per_m, 0.0)
            w[~np.isfinite(cost_to_go) | (cost_to_go == 0)] = 0.0
            descent = np.pad(heading, self.pad, constant_values=0.0)
            weight = np.pad(w, self.pad, constant_values=0.0)
        return GoalField(goal_xy_m=np.asarray(goal_xy_m, dtype=float), radius_m=float(radius_m),
                         cost_to_go=cost_to_go,
                         padded=np.pad(cost_to_go, self.pad, constant_values=np.inf),
                         descent_padded=descent, heading_weight_padded=weight)

    def padded_cells(self, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = np.floor(points_m[..., 1] * self.inv_cell).astype(np.intp)
        cols = np.floor(points_m[..., 0] * self.inv_cell).astype(np.intp)
        rows += self.pad
        cols += self.pad
        limit_r, limit_c = self.cost_padded.shape  # clamp in place (np.clip's wrapper is slow)
        np.minimum(np.maximum(rows, 0, out=rows), limit_r - 1, out=rows)
        np.minimum(np.maximum(cols, 0, out=cols), limit_c - 1, out=cols)
        return rows, cols

    def cost_to_go_at(self, goal: GoalField, xy_m: np.ndarray) -> float:
        rows, cols = self.padded_cells(np.asarray(xy_m, dtype=float)[None])
        return float(goal.padded[rows[0], cols[0]])

    def cost(self, pose: np.ndarray, goal: GoalField, indices: np.ndarray | None = None) -> PathCosts:
        """Cost of the paths ``indices`` (all when None) from ``pose`` = (x, y, heading)."""
        points = self.library.world_points(np.asarray(pose, dtype=float), indices)
        rows, cols = self.padded_cells(points)
        step_costs = self.cost_padded[rows[:, 1:], cols[:, 1:]] * self.library.step_m
        cumulative = np.cumsum(step_costs, axis=1)
        n_steps = step_costs.shape[1]
        dx = points[:, 1:, 0] - goal.goal_xy_m[0]
        dy = points[:, 1:, 1] - goal.goal_xy_m[1]
        inside = dx * dx + dy * dy <= goal.radius_m**2
        hits = inside.any(axis=1)
        first = np.where(hits, inside.argmax(axis=1), n_steps - 1)
        integral = cumulative[np.arange(len(first)), first]
        end_rows, end_cols = rows[:, -1], cols[:, -1]
        end_cost = goal.padded[end_rows, end_cols]
        if goal.descent_padded is not None:
            heading = pose[2] + (self.library.headings_rad[:, -1] if indices is None
                                 else self.library.headings_rad[np.asarray(indices), -1])
            turn = 0.5 * (1.0 - np.cos(heading - goal.descent_padded[end_rows, end_cols]))
            end_cost = end_cost + goal.heading_weight_padded[end_rows, end_cols] * turn
        end_cost = np.where(hits, 0.0, end_cost)
        cost = integral + end_cost
        lethal = ~np.isfinite(cost)
        return PathCosts(cost=cost, integral=integral, lethal=lethal,
                         goal_sample=np.where(hits, first + 1, -1), points_m=points,
                         step_costs=step_costs)


def descent_headings(cost_to_go: np.ndarray) -> np.ndarray:
    """(H, W) heading (rad, world frame) towards the 8-neighbour with the lowest cost-to-go,
    smoothed over 3 x 3 cells (0 where the cost-to-go is infinite)."""
    from scipy import ndimage

    height, width = cost_to_go.shape
    padded = np.pad(cost_to_go, 1, constant_values=np.inf)
    best = np.full((height, width), np.inf)
    angle = np.zeros((height, width))
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == dc == 0:
                continue
            neighbour = padded[1 + dr:1 + dr + height, 1 + dc:1 + dc + width]
            step = np.hypot(dr, dc)
            with np.errstate(invalid="ignore"):  # inf - inf where both are cut off
                slope = (neighbour - cost_to_go) / step
            better = slope < best
            best = np.where(better, slope, best)
            angle = np.where(better, np.arctan2(dr, dc), angle)
    valid = np.isfinite(cost_to_go) & np.isfinite(best)
    cx = ndimage.uniform_filter(np.where(valid, np.cos(angle), 0.0), 3, mode="constant")
    cy = ndimage.uniform_filter(np.where(valid, np.sin(angle), 0.0), 3, mode="constant")
    return np.where(valid, np.arctan2(cy, cx), 0.0)
