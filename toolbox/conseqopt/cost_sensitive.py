"""Cost-sensitive multi-class learners: ``fit(X, costs)`` with one cost per class per example.

``costs`` has shape ``(n_examples, n_classes)``; the best class of an example costs 0 (the
paper's marginal loss matrix ``M_L``). Both learners follow the scikit-learn estimator
contract and expose ``decision_function`` (higher is better), which ConSeqOpt uses to pick
the best class not already chosen in an earlier slot.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.linear_model import Ridge
from sklearn.utils import check_random_state, get_tags
from sklearn.utils.validation import check_is_fitted

from toolbox.conseqopt._validation import check_context, check_outcomes


def _check_costs(X, costs):
    costs = check_outcomes(costs, name="costs").astype(float, copy=False)
    X = check_context(X, n_env=costs.shape[0], name="X")
    return X, costs


class CostSensitiveRegression(ClassifierMixin, BaseEstimator):
    """Regression reduction: one regressor per class predicts that class's cost.

    ``predict`` returns the class of smallest predicted cost. Regressors that handle several
    outputs natively (Ridge, trees, k-NN) are fitted once on the whole cost matrix, which is
    the same model as one fit per class; others are cloned once per class, as
    ``OneVsRestClassifier`` does.

    Parameters
    ----------
    regressor : scikit-learn regressor, default ``Ridge(alpha=1.0)``

    Attributes
    ----------
    estimators_ : list of regressors
        One fitted clone of ``regressor`` on the whole cost matrix (multi-output regressors),
        else one per class.
    n_classes_ : int
        Number of classes (columns of the training costs).
    classes_ : ndarray of shape (n_classes_,)
        ``0, 1, ..., n_classes_ - 1``.
    n_features_in_ : int
        Number of features seen in ``fit``.
    """

    def __init__(self, regressor=None):
        self.regressor = regressor

    def fit(self, X, costs):
        X, costs = _check_costs(X, costs)
        base = Ridge(alpha=1.0) if self.regressor is None else self.regressor
        self.n_classes_ = costs.shape[1]
        self.classes_ = np.arange(self.n_classes_)
        self.n_features_in_ = X.shape[1]
        if get_tags(base).target_tags.multi_output:
            self.estimators_ = [clone(base).fit(X, costs)]
        else:
            self.estimators_ = [clone(base).fit(X, costs[:, c]) for c in range(self.n_classes_)]
        return self

    def predict_costs(self, X) -> np.ndarray:
        """Predicted cost of every class: shape ``(n_examples, n_classes)``."""
        check_is_fitted(self, "estimators_")
        X = check_context(X, name="X")
        if len(self.estimators_) == 1 and self.n_classes_ > 1:
            return np.asarray(self.estimators_[0].predict(X), dtype=float).reshape(len(X), -1)
        return np.column_stack([est.predict(X) for est in self.estimators_]).astype(float)

    def decision_function(self, X) -> np.ndarray:
        return -self.predict_costs(X)

    def predict(self, X) -> np.ndarray:
        return self.decision_function(X).argmax(axis=1)


class OnlineSlackRescalingSVM(ClassifierMixin, BaseEstimator):
    """Online linear multi-class SVM with slack rescaling (the paper's rover learner).

    Scores ``s = W x + b``; for an example with costs ``c`` and best class ``y* = argmin c``
    the loss is the slack-rescaled multi-class hinge
    ``max_y c_y * max(0, 1 - (s_{y*} - s_y))`` (Tsochantaridis et al. 2005), plus
    ``alpha/2 ||W||^2``. Trained by stochastic subgradient descent, one example at a time, for
    ``n_epochs`` shuffled passes with step ``1 / (alpha (t + t0))``, returning the average of
    the iterates (averaged SGD). Features are standardized with the training mean and
    standard deviation.

    Parameters
    ----------
    alpha : float, default 1e-3
        L2 regularization strength.
    n_epochs : int, default 5
    eta0 : float, default 0.5
        First step size (fixes ``t0 = 1 / (alpha eta0)``).
    normalize_costs : bool, default False
        Rescale each example's costs so that its worst class costs 1 (an example whose
        classes all cost the same carries no information and is skipped). Off by default: on
        the rover's states it made the lists worse (mean best cost at N = 30: 161 against 113
        unscaled, quickstart scenario).
    random_state : int, RandomState or None
        Shuffling order.

    Attributes
    ----------
    coef_ : ndarray of shape (n_classes_, n_features_in_)
        Averaged weights, on standardized features.
    intercept_ : ndarray of shape (n_classes_,)
        Averaged biases.
    mean_ : ndarray of shape (n_features_in_,)
        Training mean of every feature.
    scale_ : ndarray of shape (n_features_in_,)
        Training standard deviation of every feature (1 where it is 0).
    n_classes_ : int
        Number of classes (columns of the training costs).
    classes_ : ndarray of shape (n_classes_,)
        ``0, 1, ..., n_classes_ - 1``.
    n_features_in_ : int
        Number of features seen in ``fit``.
    """

    def __init__(self, alpha: float = 1e-3, n_epochs: int = 5, eta0: float = 0.5,
                 normalize_costs: bool = False, random_state=None):
        self.alpha = alpha
        self.n_epochs = n_epochs
        self.eta0 = eta0
        self.normalize_costs = normalize_costs
        self.random_state = random_state

    def fit(self, X, costs):
        X, costs = _check_costs(X, costs)
        for name, value, low in (("alpha", self.alpha, 0.0), ("eta0", self.eta0, 0.0)):
            if not value > low:
                raise ValueError(
                    f"The '{name}' parameter of OnlineSlackRescalingSVM must be > {low}. "
                    f"Got {value!r} instead."
                )
        if not (isinstance(self.n_epochs, (int, np.integer)) and self.n_epochs >= 1):
            raise ValueError(
                "The 'n_epochs' parameter of OnlineSlackRescalingSVM must be an int >= 1. "
                f"Got {self.n_epochs!r} instead."
            )
        rng = check_random_state(self.random_state)
        if self.normalize_costs:
            spread = costs.max(axis=1, keepdims=True) - costs.min(axis=1, keepdims=True)
            costs = np.divide(costs - costs.min(axis=1, keepdims=True), spread,
                              out=np.zeros_like(costs), where=spread > 0)
        n, d = X.shape
        n_classes = costs.shape[1]
        self.mean_ = X.mean(axis=0)
        scale = X.std(axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)
        Z = np.column_stack([(X - self.mean_) / self.scale_, np.ones(n)])  # bias as a feature
        # Lazy form (Shalev-Shwartz et al. 2007; Xu 2011): W_t = a_t V_t, so the shrink
        # W *= 1 - eta alpha is one scalar product and an update touches two rows. The sum of
        # the iterates, for averaging, is A_t V_t - U_t with A_t = sum_{s<=t} a_s; a change dV
        # of V at step t adds A_{t-1} dV to U. Same iterates as the plain form, O(d) per step
        # beside the scores instead of O(n_classes d).
        V = np.zeros((n_classes, d + 1))
        U = np.zeros_like(V)
        a, A = 1.0, 0.0
        best = costs.argmin(axis=1)
        t0 = 1.0 / (self.alpha * self.eta0)
        t = 0
        for _ in range(self.n_epochs):
            for i in rng.permutation(n):
                eta = 1.0 / (self.alpha * (t + t0))
                z, c, y_star = Z[i], costs[i], best[i]
                s = a * (V @ z)
                violation = c * (1.0 - s[y_star] + s)
                violation[y_star] = 0.0
                y_hat = int(violation.argmax())
                a *= 1.0 - eta * self.alpha
                if a < 1e-6:  # fold the scale into V before it underflows (or turns <= 0)
                    total = A * V - U
                    V *= a
                    a = 1.0
                    U = A * V - total
                if violation[y_hat] > 0.0:
                    dV = (eta * c[y_hat] / a) * z
                    V[y_hat] -= dV
                    U[y_hat] -= A * dV
                    V[y_star] += dV
                    U[y_star] += A * dV
                A += a
                t += 1
        W_sum = A * V - U
        self.coef_ = W_sum[:, :d] / t
        self.intercept_ = W_sum[:, d] / t
        self.n_classes_ = n_classes
        self.classes_ = np.arange(n_classes)
        self.n_features_in_ = d
        return self

    def decision_function(self, X) -> np.ndarray:
        check_is_fitted(self, "coef_")
        X = check_context(X, name="X")
        return ((X - self.mean_) / self.scale_) @ self.coef_.T + self.intercept_

    def predict(self, X) -> np.ndarray:
        return self.decision_function(X).argmax(axis=1)


def plain_slack_svm_iterates(X, costs, alpha: float, n_epochs: int, eta0: float, random_state):
    """The textbook form of :class:`OnlineSlackRescalingSVM`'s updates: the whole ``W`` is
    shrunk and summed every step. Returns the averaged ``(coef, intercept)``. A reference for
    tests and benchmarks (the estimator computes the same iterates in O(d) per step)."""
    X, costs = _check_costs(X, costs)
    rng = check_random_state(random_state)
    mean, std = X.mean(axis=0), X.std(axis=0)
    Z = np.column_stack([(X - mean) / np.where(std > 0, std, 1.0), np.ones(len(X))])
    W = np.zeros((costs.shape[1], Z.shape[1]))
    W_sum = np.zeros_like(W)
    best, t0, t = costs.argmin(axis=1), 1.0 / (alpha * eta0), 0
    for _ in range(n_epochs):
        for i in rng.permutation(len(X)):
            eta = 1.0 / (alpha * (t + t0))
            s = W @ Z[i]
            violation = costs[i] * (1.0 - s[best[i]] + s)
            violation[best[i]] = 0.0
            y_hat = int(violation.argmax())
            W *= 1.0 - eta * alpha
            if violation[y_hat] > 0.0:
                W[y_hat] -= eta * costs[i, y_hat] * Z[i]
                W[best[i]] += eta * costs[i, y_hat] * Z[i]
            W_sum += W
            t += 1
    return W_sum[:, :-1] / t, W_sum[:, -1] / t


class ConstantScores(BaseEstimator):
    """Fallback for a slot whose targets never vary: the same scores for every example.

    Parameters
    ----------
    scores : float or array-like of shape (n_classes,)
        A constant prediction (a float) or constant scores per class (an array).

    Attributes
    ----------
    scores_ : ndarray
        ``scores`` as a float array.
    """

    def __init__(self, scores=None):
        self.scores = scores

    def fit(self, X, y=None):
        self.scores_ = np.asarray(self.scores, dtype=float)
        return self

    def decision_function(self, X) -> np.ndarray:
        return np.broadcast_to(self.scores_, (len(X), self.scores_.size)).copy()

    def predict(self, X) -> np.ndarray:
        if self.scores_.ndim == 0:
            return np.full(len(X), float(self.scores_))
        return self.decision_function(X).argmax(axis=1)
