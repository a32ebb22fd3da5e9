"""The tree fast path: a fitted forest of shallow regression trees scored without scikit-learn's
per-tree overhead.

A forest's ``predict`` validates its input and runs every tree through joblib, about 0.3 ms a
tree however few rows it gets: 10-30 ms for the 30 actions of one environment, per slot. For a
small query :class:`ForestPredictor` walks every tree at once with numpy (one gather per level)
and gives exactly what the forest gives: the rows are rounded to float32 as scikit-learn does,
each node keeps its float64 threshold, and the trees' leaf values are summed in the forest's
order before dividing by their number (the forest's own sum with ``n_jobs=1``). A large query
goes to the forest's ``predict``, which is faster there and equal.
"""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor

__all__ = ["MAX_COMPILED_DEPTH", "ForestPredictor", "compiled_forest"]

MAX_COMPILED_DEPTH = 12  # deeper forests keep their own predict (they grow too many nodes)
_MAX_COMPILED_NODES = 1 << 18  # node arrays of at most ~5 MB beside the forest
_MAX_STEPS = 300_000  # rows x trees x levels of one vectorized walk; larger queries: the forest


class ForestPredictor:
    """``forest.predict`` of a fitted :class:`~sklearn.ensemble.ExtraTreesRegressor` or
    :class:`~sklearn.ensemble.RandomForestRegressor` (picklable, unlike a closure).

    The nodes of all trees sit in one set of arrays; a leaf points to itself, so every row
    walks ``depth`` levels and stays at its leaf once there.
    """

    def __init__(self, forest):
        trees = [e.tree_ for e in forest.estimators_]
        sizes = np.array([t.node_count for t in trees])
        self.roots = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        left, right, feature, threshold = [], [], [], []
        for tree, offset in zip(trees, self.roots):
            leaf = tree.children_left < 0
            own = np.arange(tree.node_count) + offset
            left.append(np.where(leaf, own, tree.children_left + offset))
            right.append(np.where(leaf, own, tree.children_right + offset))
            feature.append(np.where(leaf, 0, tree.feature))
            threshold.append(np.where(leaf, 0.0, tree.threshold))
        self.left, self.right = np.concatenate(left), np.concatenate(right)
        self.feature, self.threshold = np.concatenate(feature), np.concatenate(threshold)
        self.value = np.concatenate([t.value[:, :, 0] for t in trees])  # (nodes, n_outputs)
        self.depth = max(t.max_depth for t in trees)
        self.forest = forest

    def __call__(self, Z) -> np.ndarray:
        Z = np.asarray(Z, dtype=np.float32)  # the forest's own rounding of its input
        n_rows, n_features = Z.shape
        n_trees = len(self.roots)
        if (n_rows * n_trees * max(self.depth, 1) > _MAX_STEPS or np.isnan(Z).any()
                or n_features != self.forest.n_features_in_):
            return self.forest.predict(Z)  # equal there (or its own error)
        flat = Z.astype(np.float64).ravel()
        start = (np.arange(n_rows) * n_features)[None, :]
        node = np.repeat(self.roots[:, None], n_rows, axis=1)  # (n_trees, n_rows)
        for _ in range(self.depth):
            x = flat[start + self.feature[node]]
            node = np.where(x <= self.threshold[node], self.left[node], self.right[node])
        leaves = self.value[node]  # (n_trees, n_rows, n_outputs)
        out = np.zeros((n_rows, self.value.shape[1]))
        for tree_values in leaves:  # tree by tree, the forest's order of summation
            out += tree_values
        out /= n_trees
        return out[:, 0] if out.shape[1] == 1 else out


def compiled_forest(estimator) -> ForestPredictor | None:
    """A :class:`ForestPredictor` for a fitted forest of regression trees at most
    :data:`MAX_COMPILED_DEPTH` deep; None for anything else."""
    if not isinstance(estimator, (ExtraTreesRegressor, RandomForestRegressor)):
        return None
    trees = getattr(estimator, "estimators_", None)
    if not trees or max(e.tree_.max_depth for e in trees) > MAX_COMPILED_DEPTH \
            or sum(e.tree_.node_count for e in trees) > _MAX_COMPILED_NODES:
        return None
    return ForestPredictor(estimator)
