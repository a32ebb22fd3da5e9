"""Cost-to-go to a goal over the whole map: 8-connected Dijkstra (scipy.sparse.csgraph).

The graph depends only on the map, so :class:`CostToGoGraph` builds it once per map and runs
one Dijkstra per goal. An edge between neighbouring non-lethal cells u, v costs
``cell_size_m * |offset| * (c(u) + c(v)) / 2`` (|offset| = 1 or sqrt 2), the trapezoid rule of
the cost per metre along the segment joining the cell centres. Lethal cells have no edges,
and a cell that cannot reach the goal gets ``inf``.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

_OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1))


def grid_graph(cost_per_m: np.ndarray, cell_size_m: float) -> csr_matrix:
    """Directed 8-connected graph (both directions stored) over the cells of a cost map."""
    height, width = cost_per_m.shape
    index = np.arange(height * width).reshape(height, width)
    sources, targets, weights = [], [], []
    for dr, dc in _OFFSETS:
        r0, r1 = 0, height - dr
        c0, c1 = max(0, -dc), width - max(0, dc)
        a = cost_per_m[r0:r1, c0:c1]
        b = cost_per_m[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        ok = np.isfinite(a) & np.isfinite(b)
        w = (cell_size_m * np.hypot(dr, dc) * 0.5) * (a[ok] + b[ok])
        u = index[r0:r1, c0:c1][ok]
        v = index[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok]
        sources += [u, v]
        targets += [v, u]
        weights += [w, w]
    n = height * width
    return csr_matrix((np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))),
                      shape=(n, n))


class CostToGoGraph:
    """The 8-connected graph of one map; :meth:`cost_to_go` runs Dijkstra from a goal cell."""

    def __init__(self, cost_per_m: np.ndarray, cell_size_m: float) -> None:
        if np.any(np.asarray(cost_per_m)[np.isfinite(cost_per_m)] <= 0):
            raise ValueError("cost_per_m must be > 0 on non-lethal cells (csgraph drops zero edges)")
        self.shape = cost_per_m.shape
        self.lethal = ~np.isfinite(cost_per_m)
        self.graph = grid_graph(cost_per_m, cell_size_m)

    def cost_to_go(self, goal_cell: tuple[int, int]) -> np.ndarray:
        """(H, W) float64 cost from every cell to ``goal_cell`` (row, col); inf if unreachable."""
        row, col = int(goal_cell[0]), int(goal_cell[1])
        if not (0 <= row < self.shape[0] and 0 <= col < self.shape[1]):
            raise ValueError(f"goal cell {goal_cell} is outside the {self.shape} map")
        if self.lethal[row, col]:
            raise ValueError(f"goal cell {goal_cell} is lethal")
        distances = dijkstra(self.graph, directed=True, indices=row * self.shape[1] + col)
        return distances.reshape(self.shape)


def cost_to_go(cost_per_m: np.ndarray, cell_size_m: float, goal_cell: tuple[int, int]) -> np.ndarray:
    """One-shot cost-to-go (builds the graph each call; use :class:`CostToGoGraph` per map)."""
    return CostToGoGraph(cost_per_m, cell_size_m).cost_to_go(goal_cell)
