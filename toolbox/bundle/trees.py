"""The trees of a built bundle estimator, checked before anything predicts with them.

scikit-learn walks a fitted tree in compiled code without bounds checks: a child index past
the end of the node array, a cycle, or a feature index past the input's columns read outside
memory or loop forever. skops only checks a tree's type, so :func:`check_trees` checks the
structure of every tree of the estimator a bundle built (found by walking its attributes):
every split node's children come after it and inside the node array, its feature is a column
of the input the ensemble accepts, and no gradient-boosting node or binning is categorical
(the toolbox's features are numbers; categorical splits index further bitsets).
"""

from __future__ import annotations

from types import MethodType

import numpy as np

from toolbox.bundle.read import BundleError

_LEAVES = (str, bytes, int, float, np.ndarray, np.generic)


def check_trees(estimator, where) -> int:
    """The number of trees checked in ``estimator``; BundleError for a malformed one."""
    from sklearn.ensemble import ExtraTreesRegressor, HistGradientBoostingRegressor
    from sklearn.ensemble._hist_gradient_boosting.predictor import TreePredictor
    from sklearn.tree import ExtraTreeRegressor

    checked, seen, stack = 0, set(), [estimator]
    while stack:
        item = stack.pop()
        if item is None or id(item) in seen or isinstance(item, _LEAVES):
            continue
        seen.add(id(item))
        kind = type(item)
        if kind is ExtraTreesRegressor:
            _check_forest(item, ExtraTreeRegressor, where)
        elif kind is ExtraTreeRegressor and hasattr(item, "tree_"):
            _check_tree(item, where)
            checked += 1
        elif kind is HistGradientBoostingRegressor and hasattr(item, "_predictors"):
            checked += _check_boosting(item, TreePredictor, where)
        if isinstance(item, (list, tuple)):
            stack.extend(item)
        elif isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, MethodType):
            stack.append(item.__self__)
        elif hasattr(item, "__dict__"):
            stack.extend(vars(item).values())
    return checked


def _fail(where, problem: str):
    raise BundleError(f"{where}: {problem}; the file was not written by a fit of this toolbox")


def _count(value) -> int:
    return value if type(value) is int and value >= 0 else -1


def _split_nodes(left: np.ndarray, right: np.ndarray, leaf: np.ndarray, where) -> np.ndarray:
    """Indices of the split nodes, once each split's children are checked to follow it."""
    n = len(left)
    split = np.flatnonzero(~leaf)
    if n == 0 or np.any(left[split] <= split) or np.any(right[split] <= split) \
            or np.any(left[split] >= n) or np.any(right[split] >= n):
        _fail(where, "a tree has a split whose children are not later nodes of the tree")
    return split


def _check_forest(forest, tree_class, where) -> None:
    n_features, trees = _count(getattr(forest, "n_features_in_", None)), getattr(forest, "estimators_", [])
    if not isinstance(trees, list):
        _fail(where, "a forest's trees are not a list")
    for tree in trees:
        if type(tree) is not tree_class or _count(getattr(tree, "n_features_in_", None)) != n_features:
            _fail(where, "a forest holds a tree of another kind or another number of features")


def _check_tree(estimator, where) -> None:
    from sklearn.tree._tree import Tree

    tree = estimator.tree_
    if type(tree) is not Tree or tree.n_features != _count(getattr(estimator, "n_features_in_", None)):
        _fail(where, "a tree's number of features differs from its estimator's")
    left, right = np.asarray(tree.children_left), np.asarray(tree.children_right)
    leaf = (left == -1) & (right == -1)
    split = _split_nodes(left, right, leaf, where)
    feature = np.asarray(tree.feature)[split]
    if np.any(feature < 0) or np.any(feature >= tree.n_features):
        _fail(where, "a tree splits on a feature it does not have")
    kinds = getattr(tree, "split_kind", None)  # scikit-learn >= 1.10: numeric or categorical
    if kinds is not None and np.any(np.asarray(kinds)[split] != 0):
        _fail(where, "a tree has a categorical split")


def _check_boosting(model, predictor_class, where) -> int:
    from sklearn.ensemble._hist_gradient_boosting.common import PREDICTOR_RECORD_DTYPE

    n_features = _count(getattr(model, "n_features_in_", None))
    mapper = getattr(model, "_bin_mapper", None)
    categorical = getattr(mapper, "is_categorical_", None)
    if getattr(model, "is_categorical_", None) is not None \
            or getattr(mapper, "known_categories", None) is not None \
            or not isinstance(categorical, np.ndarray) or categorical.any():
        _fail(where, "a gradient-boosting model has categorical features")
    iterations = getattr(model, "_predictors", None)
    if not isinstance(iterations, list) or not all(isinstance(trees, list) for trees in iterations):
        _fail(where, "a gradient-boosting model's trees are not a list per iteration")
    count = 0
    for tree in (t for trees in iterations for t in trees):
        nodes = getattr(tree, "nodes", None)
        if type(tree) is not predictor_class or not isinstance(nodes, np.ndarray) \
                or nodes.dtype != PREDICTOR_RECORD_DTYPE or nodes.ndim != 1:
            _fail(where, "a gradient-boosting tree is not a tree predictor of scikit-learn's record type")
        split = _split_nodes(nodes["left"].astype(np.int64), nodes["right"].astype(np.int64),
                             nodes["is_leaf"] != 0, where)
        if np.any(nodes["is_categorical"] != 0):
            _fail(where, "a gradient-boosting tree has a categorical split")
        feature = nodes["feature_idx"][split]
        if np.any(feature < 0) or np.any(feature >= n_features):
            _fail(where, "a gradient-boosting tree splits on a feature the model does not have")
        count += 1
    return count
