"""The linear fast path: scoring every action of a library without scikit-learn's overhead.

A query of ConSeqOpt regression or SCP scores every action of the library once per slot.
Two things make that fast:

* :func:`compiled_predict` and :func:`compiled_scores` fold a fitted
  ``[StandardScaler] -> linear model`` (or the cost-sensitive classifiers' linear scores) into
  one :class:`LinearPredictor` ``Z @ W + b``, skipping scikit-learn's per-call input
  validation (~0.2 ms, several times the arithmetic of a slot). A shallow forest of
  regression trees becomes a :class:`~toolbox.conseqopt.trees.ForestPredictor`. Any other
  estimator keeps its own ``predict`` / ``decision_function``.
* :class:`SlotFeatures` keeps the per-action features of the next slot up to date as actions
  are chosen and applies a linear predictor block by block, without building the concatenated
  rows; :func:`first_block_scores` computes the ``F_a`` block of every slot at once.

Both paths give what the estimator gives on the concatenated rows (tested).
"""

from __future__ import annotations

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from toolbox.conseqopt.cost_sensitive import CostSensitiveRegression, OnlineSlackRescalingSVM
from toolbox.conseqopt.trees import ForestPredictor, compiled_forest

__all__ = [
    "CHUNK",
    "LinearPredictor",
    "Negated",
    "SlotFeatures",
    "compiled_predict",
    "compiled_scores",
    "first_block_scores",
    "is_linear",
]

CHUNK = 256  # environments per block when a non-linear predictor scores every action
_CACHE_BLOCK = 1 << 18  # numbers per block of an in-place update (2 MB of float64)


class LinearPredictor:
    """``Z @ W + b`` (picklable, unlike a closure)."""

    def __init__(self, W: np.ndarray, b):
        self.W, self.b = W, b

    def __call__(self, Z) -> np.ndarray:
        return np.asarray(Z, dtype=float) @ self.W + self.b


class Negated:
    """``-predict(Z)``: predicted costs as scores (picklable, unlike a closure)."""

    def __init__(self, predict):
        self.predict = predict

    def __call__(self, Z) -> np.ndarray:
        return -self.predict(Z)


def compiled_predict(estimator):
    """A fast ``predict`` for fitted linear models (optionally after a StandardScaler) and
    shallow forests.

    For a fitted ``[StandardScaler] -> linear model`` the prediction is folded into one
    ``Z @ w + b``, a forest of regression trees at most
    :data:`~toolbox.conseqopt.trees.MAX_COMPILED_DEPTH` deep is walked by
    :class:`~toolbox.conseqopt.trees.ForestPredictor` (both tested equal to
    ``estimator.predict``); any other estimator keeps its own ``predict``.
    """
    forest = compiled_forest(estimator)
    if forest is not None:
        return forest
    steps = [s for _, s in estimator.steps] if isinstance(estimator, Pipeline) else [estimator]
    *pre, last = steps
    coef = getattr(last, "coef_", None)
    if coef is None or np.ndim(coef) not in (1, 2) or not all(isinstance(p, StandardScaler) for p in pre):
        return estimator.predict
    W = np.asarray(coef, dtype=float).T  # (n_features,) or (n_features, n_outputs)
    b = np.asarray(getattr(last, "intercept_", 0.0), dtype=float) + np.zeros(W.shape[1:])
    for scaler in reversed(pre):
        scale = scaler.scale_ if scaler.scale_ is not None else np.ones(W.shape[0])
        mean = scaler.mean_ if scaler.mean_ is not None else np.zeros(W.shape[0])
        W = W / (scale if W.ndim == 1 else scale[:, None])
        b = b - mean @ W
    return LinearPredictor(W, b)


def compiled_scores(estimator):
    """A fast ``decision_function`` of a slot's fitted cost-sensitive classifier: linear for
    :class:`CostSensitiveRegression` over one linear multi-output regressor and for
    :class:`OnlineSlackRescalingSVM`, the negated forest walk for one shallow multi-output
    forest; otherwise the classifier's own ``decision_function``."""
    if isinstance(estimator, CostSensitiveRegression) and len(estimator.estimators_) == 1 \
            and estimator.n_classes_ > 1:
        predict = compiled_predict(estimator.estimators_[0])
        if isinstance(predict, LinearPredictor):
            return LinearPredictor(-predict.W, -predict.b)
        if isinstance(predict, ForestPredictor):
            return Negated(predict)
    if isinstance(estimator, OnlineSlackRescalingSVM):
        W = estimator.coef_.T / estimator.scale_[:, None]
        return LinearPredictor(W, estimator.intercept_ - estimator.mean_ @ W)
    return estimator.decision_function


def is_linear(predictor, n_inputs: int) -> bool:
    """True for a single-output :class:`LinearPredictor` on ``n_inputs`` features."""
    return isinstance(predictor, LinearPredictor) and predictor.W.shape == (n_inputs,)


def _flat(A: np.ndarray) -> np.ndarray:
    """``(n, m, d)`` as ``(n * m, d)`` rows (a view when contiguous)."""
    return A.reshape(-1, A.shape[-1])


def first_block_scores(F: np.ndarray, predictors) -> np.ndarray | None:
    """``F_a . w_0`` of every slot's linear predictor at once, ``(n, n_actions, n_slots)``;
    None unless every predictor is linear."""
    d = F.shape[2]
    if not predictors or not all(isinstance(p, LinearPredictor) and p.W.ndim == 1
                                 and p.W.shape[0] >= d for p in predictors):
        return None
    W0 = np.stack([p.W[:d] for p in predictors], axis=1)
    return (_flat(F) @ W0).reshape(F.shape[0], F.shape[1], len(predictors))


class SlotFeatures:
    """Per-action features of a slot, kept up to date as actions are chosen.

    ``[F_a, d(F_a, F_s1), ..., d(F_a, F_sk)]`` (``concat``) or ``[F_a, min_j |F_a - F_sj|]``
    (``min``), with ``d`` the absolute (``"abs"``) or signed (``"signed"``) element-wise
    difference; each pick adds one difference (or updates the minimum) instead of recomputing
    the whole prefix, so a list of N costs O(N) passes over the library, not O(N^2).
    A linear predictor is applied block by block (``F_a . w_0 + sum_j part_j . w_j + b``)
    without building the concatenated rows.
    """

    def __init__(self, F: np.ndarray, difference: str, aggregate: str):
        self.F, self.difference, self.aggregate = F, difference, aggregate
        self.parts: list[np.ndarray] = []
        self._rows = np.arange(F.shape[0])

    def add(self, picks: np.ndarray) -> None:
        chosen = self.F[self._rows, picks][:, None, :]
        if self.aggregate == "min" and self.parts:
            nearest = self.parts[0]
            step = max(1, _CACHE_BLOCK // max(1, self.F[0].size))  # blocks that stay in cache
            for start in range(0, len(self.F), step):  # in place, one block at a time
                block = slice(start, start + step)
                diff = np.subtract(self.F[block], chosen[block])
                np.abs(diff, out=diff)
                np.minimum(nearest[block], diff, out=nearest[block])
            return
        diff = self.F - chosen
        if self.aggregate == "min" or self.difference == "abs":
            np.abs(diff, out=diff)
        self.parts.append(diff)

    def _block(self, rows, columns=None) -> np.ndarray:
        arrays = [self.F[rows]] + [p[rows] for p in self.parts]
        if columns is not None:
            local = np.arange(len(columns))[:, None]
            arrays = [a[local, columns] for a in arrays]
        Z = np.concatenate(arrays, axis=2)
        return Z.reshape(-1, Z.shape[2])

    def rows(self, columns: np.ndarray) -> np.ndarray:
        """Training rows: the given action columns of every environment."""
        return self._block(slice(None), columns)

    def linear_scores(self, W: np.ndarray, constant, first: np.ndarray | None = None) -> np.ndarray:
        """``F_a . W[:d] + sum_j part_j . W[jd:(j+1)d] + constant`` for every action, without
        concatenating the rows (``first``: the ``F_a`` term, computed beforehand)."""
        n, n_actions, d = self.F.shape
        out = (_flat(self.F) @ W[:d]).reshape(n, n_actions) if first is None else first.copy()
        for j, part in enumerate(self.parts, start=1):
            out += (_flat(part) @ W[j * d:(j + 1) * d]).reshape(n, n_actions)
        out += constant
        return out

    def scores(self, predictor, first: np.ndarray | None = None) -> np.ndarray:
        """``predictor`` on every action of every environment. ``first`` may hold the
        ``F_a . w_0`` part of a linear predictor, computed beforehand."""
        n, n_actions, d = self.F.shape
        if is_linear(predictor, d * (1 + len(self.parts))):
            return self.linear_scores(predictor.W, predictor.b, first)
        out = np.empty((n, n_actions))
        for start in range(0, n, CHUNK):
            block = slice(start, start + CHUNK)
            Z = self._block(block)
            out[block] = np.asarray(predictor(Z), dtype=float).reshape(-1, n_actions)
        return out
