"""ConSeqOpt (Algorithms 1 and 2 of Dey et al.) and SCP (Ross et al., ICML 2013).

All three predict, per environment, an ordered list of ``n_slots`` distinct action indices.
They follow the scikit-learn estimator contract: ``__init__`` only stores parameters, ``fit``
validates and returns ``self``, learned attributes end in ``_`` and a second ``fit`` forgets
the first.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, clone
from sklearn.linear_model import Ridge
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from toolbox.conseqopt._validation import (
    check_action_features,
    check_context,
    check_n_slots,
    check_outcomes,
    check_predict_slots,
)
from toolbox.conseqopt.cost_sensitive import (
    ConstantScores,
    CostSensitiveRegression,
    OnlineSlackRescalingSVM,
)
from toolbox.conseqopt.objectives import default_objective

__all__ = [
    "ConSeqOptClassifier",
    "ConSeqOptRegressor",
    "SCP",
    "context_action_features",
    "default_regressor",
]


def default_regressor():
    """Standardized ridge regression: the default squared-loss regressor of every slot."""
    return make_pipeline(StandardScaler(), Ridge(alpha=1.0))


def context_action_features(X, n_actions: int) -> np.ndarray:
    """Per-action features from context features: ``[X ⊗ onehot(a), onehot(a)]``.

    Lets the regression methods (Algorithm 2, SCP, SortFirstSlot) run on a domain that only
    describes environments: a linear model on these features has one weight vector and one
    bias per action, i.e. the regression reduction of Algorithm 1. Shape
    ``(n_environments, n_actions, n_actions * (n_features + 1))``.
    """
    X = check_context(X)
    eye = np.eye(n_actions)
    inter = np.einsum("ab,nf->nabf", eye, X).reshape(len(X), n_actions, -1)
    return np.concatenate([inter, np.broadcast_to(eye, (len(X), n_actions, n_actions))], axis=2)


def _seeded_clone(estimator, rng: np.random.RandomState):
    """Clone ``estimator`` and give every ``random_state`` parameter a draw from ``rng``."""
    est = clone(estimator)
    seeds = {
        key: int(rng.randint(np.iinfo(np.int32).max))
        for key in sorted(est.get_params(deep=True))
        if key == "random_state" or key.endswith("__random_state")
    }
    if seeds:
        est.set_params(**seeds)
    return est


def _compiled_predict(estimator):
    """A fast ``predict`` for fitted linear models (optionally after a StandardScaler).

    scikit-learn's input validation costs ~0.2 ms per call, several times the arithmetic of
    a per-slot linear prediction; a query calls one predictor per slot. For a fitted
    ``[StandardScaler] -> linear model`` the prediction is folded into one ``Z @ w + b``
    (tested equal to ``estimator.predict``); any other estimator keeps its own ``predict``.
    """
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
    return _LinearPredictor(W, b)


def _compiled_scores(estimator):
    """Fast ``decision_function`` of a slot's cost-sensitive classifier (see above)."""
    if isinstance(estimator, CostSensitiveRegression) and len(estimator.estimators_) == 1 \
            and estimator.n_classes_ > 1:
        predict = _compiled_predict(estimator.estimators_[0])
        if isinstance(predict, _LinearPredictor):
            return _LinearPredictor(-predict.W, -predict.b)
    if isinstance(estimator, OnlineSlackRescalingSVM):
        W = estimator.coef_.T / estimator.scale_[:, None]
        return _LinearPredictor(W, estimator.intercept_ - estimator.mean_ @ W)
    return estimator.decision_function


class _LinearPredictor:
    """``Z @ W + b`` (picklable, unlike a closure)."""

    def __init__(self, W: np.ndarray, b):
        self.W, self.b = W, b

    def __call__(self, Z) -> np.ndarray:
        return np.asarray(Z, dtype=float) @ self.W + self.b


def _pick(scores: np.ndarray, lists: np.ndarray) -> np.ndarray:
    """Best-scoring action per row among those not already in the row's list."""
    scores = np.array(scores, dtype=float, copy=True)
    if lists.shape[1]:
        scores[np.arange(len(scores))[:, None], lists] = -np.inf
    return scores.argmax(axis=1)


def _append(lists: np.ndarray, picks: np.ndarray) -> np.ndarray:
    return np.column_stack([lists, picks]).astype(np.intp)


def _empty_lists(n: int) -> np.ndarray:
    return np.empty((n, 0), dtype=np.intp)


def _rows_constant(matrix: np.ndarray) -> bool:
    """True when every row is the same: a predictor that ignores features is exact."""
    return bool(np.all(matrix == matrix[:1]))


class ConSeqOptClassifier(BaseEstimator):
    """Algorithm 1: one cost-sensitive multi-class classifier per slot.

    Slot ``i`` is trained on the marginal loss matrix ``M_L`` given the actions that the
    *trained* classifiers of slots ``1..i-1`` pick on the training environments (not the
    oracle's), then classifies the training environments to produce the next prefix.
    At prediction time an action already chosen in an earlier slot is never repeated: the
    slot's best-scoring remaining action is taken.

    Parameters
    ----------
    estimator : cost-sensitive classifier, default :class:`CostSensitiveRegression`
        Anything with ``fit(X, costs)`` and ``decision_function(X)`` (higher is better),
        e.g. :class:`OnlineSlackRescalingSVM`. Cloned once per slot.
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    random_state : int, RandomState or None
        Seeds every slot's clone of ``estimator``.
    """

    def __init__(self, estimator=None, *, n_slots: int = 3, objective=None, random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.random_state = random_state

    def fit(self, X, outcomes):
        outcomes = check_outcomes(outcomes)
        X = check_context(X, n_env=outcomes.shape[0])
        n_slots = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.objective_ = (self.objective or default_objective(outcomes)).prepare(outcomes)
        base = CostSensitiveRegression() if self.estimator is None else self.estimator
        rng = check_random_state(self.random_state)
        lists = _empty_lists(len(X))
        self.estimators_ = []
        for _ in range(n_slots):
            losses = self.objective_.loss_matrix(outcomes, lists)
            if _rows_constant(losses):
                est = ConstantScores(-losses[0]).fit(X)
            else:
                est = _seeded_clone(base, rng).fit(X, losses)
            self.estimators_.append(est)
            lists = _append(lists, _pick(est.decision_function(X), lists))
        self._scorers = [_compiled_scores(e) for e in self.estimators_]
        self.n_actions_ = outcomes.shape[1]
        self.n_features_in_ = X.shape[1]
        self.train_lists_ = lists
        return self

    def slot_scores(self, X, lists: np.ndarray, slot: int) -> np.ndarray:
        """Scores of every action for ``slot`` (0-based) given earlier picks; higher is better."""
        check_is_fitted(self, "estimators_")
        return self._scorers[slot](X)

    def predict(self, X, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimators_")
        k = check_predict_slots(n_slots, len(self.estimators_), type(self).__name__)
        X = _check_predict_context(self, X)
        lists = np.empty((len(X), k), dtype=np.intp)
        for slot in range(k):
            lists[:, slot] = _pick(self._scorers[slot](X), lists[:, :slot])
        return lists


def _check_predict_context(estimator, X, owner: str | None = None) -> np.ndarray:
    """Context features at predict time: the fitted feature count."""
    X = check_context(X)
    if X.shape[1] != estimator.n_features_in_:
        raise ValueError(
            f"'X' has {X.shape[1]} features but {owner or type(estimator).__name__} was fitted "
            f"with {estimator.n_features_in_}: shape (n_environments, {estimator.n_features_in_}) "
            "expected."
        )
    return X


def _chosen(F: np.ndarray, lists: np.ndarray) -> np.ndarray:
    """Features of the actions already listed: shape ``(n_env, k, n_features)``."""
    return F[np.arange(F.shape[0])[:, None], lists]


def _training_rows(benefit: np.ndarray, max_actions: int | None, rng: np.random.RandomState) -> np.ndarray:
    """Action columns per environment to train a slot on: all, or ``max_actions`` of them at
    random, always including the best (so every environment shows the regressor its target)."""
    n, n_actions = benefit.shape
    if max_actions is None or max_actions >= n_actions:
        return np.tile(np.arange(n_actions), (n, 1))
    keys = rng.random_sample((n, n_actions))
    keys[np.arange(n), benefit.argmax(axis=1)] = -1.0
    chosen = np.argpartition(keys, max_actions - 1, axis=1)[:, :max_actions]
    return np.sort(chosen, axis=1)  # the drawn set, in library order


_CHUNK = 256  # environments per block when scoring every action of a large library
_CACHE_BLOCK = 1 << 18  # numbers per block of an in-place update (2 MB of float64)


class ConSeqOptRegressor(BaseEstimator):
    """Algorithm 2: one squared-loss regressor per slot predicts each action's marginal benefit.

    Features are per action: ``F[e, a]`` of shape ``(n_environments, n_actions, n_features)``.
    Slot ``i`` sees ``[F[e, a], d(F[e, a], F[e, s_1]), ..., d(F[e, a], F[e, s_{i-1}])]`` where
    ``s_j`` are the actions that the trained earlier slots picked and ``d`` is the
    element-wise absolute difference (``difference="abs"``, default) or the signed one
    (``"signed"``). The absolute value is the default because with a linear regressor a
    signed difference ``w·(F_a - F_s)`` shifts every action of an environment by the same
    ``w·F_s`` and cannot change which action wins; the absolute difference measures how far
    an action is from those already chosen, which is what diversity needs.

    For long lists (the rover's N = 30) the concatenation grows with the slot; with
    ``aggregate="min"`` slot ``i`` instead sees ``[F_a, min_j |F_a - F_{s_j}|]`` (element-wise
    distance to the nearest chosen action), a fixed ``2 n_features``. With a large library,
    ``max_train_actions`` trains each slot on that many actions per environment, drawn at random
    (the best one always among them); prediction still scores every action.

    Because features are per action, :meth:`predict` accepts an ``F`` with more (or other)
    actions than seen in training: actions added to the library need no retraining.

    Parameters
    ----------
    estimator : scikit-learn regressor, default standardized ``Ridge(alpha=1.0)``
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    difference : {"abs", "signed"}, default "abs"
    aggregate : {"concat", "min"}, default "concat" (the paper's)
    max_train_actions : int or None, default None (all)
    random_state : int, RandomState or None
    """

    def __init__(self, estimator=None, *, n_slots: int = 3, objective=None,
                 difference: str = "abs", aggregate: str = "concat", max_train_actions=None,
                 random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.difference = difference
        self.aggregate = aggregate
        self.max_train_actions = max_train_actions
        self.random_state = random_state

    def _differences(self, F: np.ndarray) -> "_Differences":
        return _Differences(F, self.difference, self.aggregate)

    def _validate_params(self) -> None:
        name = type(self).__name__
        if self.difference not in ("abs", "signed"):
            raise ValueError(f"The 'difference' parameter of {name} must be 'abs' or 'signed'. "
                             f"Got {self.difference!r} instead.")
        if self.aggregate not in ("concat", "min"):
            raise ValueError(f"The 'aggregate' parameter of {name} must be 'concat' or 'min'. "
                             f"Got {self.aggregate!r} instead.")
        m = self.max_train_actions
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1):
            raise ValueError(f"The 'max_train_actions' parameter of {name} must be None or an "
                             f"int >= 1. Got {m!r} instead.")

    def fit(self, F, outcomes):
        outcomes = check_outcomes(outcomes)
        F = check_action_features(F, n_env=outcomes.shape[0], n_actions=outcomes.shape[1])
        n_slots = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self._validate_params()
        self.objective_ = (self.objective or default_objective(outcomes)).prepare(outcomes)
        base = default_regressor() if self.estimator is None else self.estimator
        rng = check_random_state(self.random_state)
        n = F.shape[0]
        rows = np.arange(n)[:, None]
        lists = _empty_lists(n)
        state = self._differences(F)
        self.estimators_, self._predictors = [], []
        for slot in range(n_slots):
            benefit = self.objective_.benefit_matrix(outcomes, lists)
            columns = _training_rows(benefit, self.max_train_actions, rng)
            Z = state.rows(columns)
            target = benefit[rows, columns].ravel()
            if np.all(target == target[0]):
                est = ConstantScores(float(target[0])).fit(Z)
            else:
                est = _seeded_clone(base, rng).fit(Z, target)
            self.estimators_.append(est)
            self._predictors.append(_compiled_predict(est))
            picks = _pick(state.scores(self._predictors[slot]), lists)
            lists = _append(lists, picks)
            state.add(picks)
        self.n_actions_ = F.shape[1]
        self.n_features_in_ = F.shape[2]
        self.train_lists_ = lists
        return self

    def slot_scores(self, F, lists: np.ndarray, slot: int) -> np.ndarray:
        """Predicted marginal benefit of every action for ``slot`` (0-based) given ``lists``."""
        check_is_fitted(self, "estimators_")
        state = self._differences(np.asarray(F, dtype=float))
        for j in range(slot):
            state.add(lists[:, j])
        return state.scores(self._predictors[slot])

    def predict(self, F, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimators_")
        k = check_predict_slots(n_slots, len(self.estimators_), type(self).__name__)
        F = _check_predict_features(self, F, k)
        lists = np.empty((F.shape[0], k), dtype=np.intp)
        state = self._differences(F)
        firsts = _first_block_scores(F, self._predictors[:k])
        for slot in range(k):
            first = None if firsts is None else firsts[..., slot]
            lists[:, slot] = _pick(state.scores(self._predictors[slot], first), lists[:, :slot])
            if slot + 1 < k:
                state.add(lists[:, slot])
        return lists


class _Differences:
    """Per-action features of a slot, kept up to date as actions are chosen.

    ``[F_a, d(F_a, F_s1), ..., d(F_a, F_sk)]`` (``concat``) or ``[F_a, min_j |F_a - F_sj|]``
    (``min``); each pick adds one difference (or updates the minimum) instead of recomputing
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
        if _is_linear(predictor, d * (1 + len(self.parts))):
            return self.linear_scores(predictor.W, predictor.b, first)
        out = np.empty((n, n_actions))
        for start in range(0, n, _CHUNK):
            block = slice(start, start + _CHUNK)
            Z = self._block(block)
            out[block] = np.asarray(predictor(Z), dtype=float).reshape(-1, n_actions)
        return out


def _is_linear(predictor, n_inputs: int) -> bool:
    return isinstance(predictor, _LinearPredictor) and predictor.W.shape == (n_inputs,)


def _flat(A: np.ndarray) -> np.ndarray:
    """``(n, m, d)`` as ``(n * m, d)`` rows (a view when contiguous)."""
    return A.reshape(-1, A.shape[-1])


def _first_block_scores(F: np.ndarray, predictors) -> np.ndarray | None:
    """``F_a . w_0`` of every slot's linear predictor at once, ``(n, n_actions, n_slots)``;
    None unless every predictor is linear."""
    d = F.shape[2]
    if not predictors or not all(isinstance(p, _LinearPredictor) and p.W.ndim == 1
                                 and p.W.shape[0] >= d for p in predictors):
        return None
    W0 = np.stack([p.W[:d] for p in predictors], axis=1)
    return (_flat(F) @ W0).reshape(F.shape[0], F.shape[1], len(predictors))


def _check_predict_features(estimator, F, n_slots: int) -> np.ndarray:
    """Per-action features at predict time: any number of actions, the fitted feature count."""
    F = check_action_features(F)
    name = type(estimator).__name__
    if F.shape[2] != estimator.n_features_in_:
        raise ValueError(
            f"'F' has {F.shape[2]} features per action but {name} was fitted with "
            f"{estimator.n_features_in_}: shape (n_environments, n_actions, "
            f"{estimator.n_features_in_}) expected."
        )
    if F.shape[1] < n_slots:
        raise ValueError(f"'F' has {F.shape[1]} actions, fewer than the {n_slots} slots to fill.")
    return F


class SCP(BaseEstimator):
    """SCP: one regressor shared by every slot (after Ross et al., ICML 2013).

    Ross, Zhou, Yue, Dey and Bagnell, "Learning Policies for Contextual Submodular
    Prediction", learn a *single* policy that scores an action given the context and the
    list built so far, trained by a no-regret reduction on examples from every slot. No
    public implementation exists; this one does the following:

    * List features of action ``a`` after prefix ``S`` (fixed size for every slot):
      ``[F[a], min_{s in S} |F[a] - F[s]| (element-wise; 0 for an empty prefix),
      1{S empty}, |S| / n_slots]``.
    * Targets: the true marginal benefit ``f(S + a) - f(S)`` of every action.
    * Training by data aggregation (DAgger-style, as in Ross et al.): round 0 collects the
      examples of every slot along the greedy oracle's prefixes; each later round rolls out
      the current policy on the training environments, adds the examples of every slot
      along *its* prefixes to the aggregate, and refits one regressor on all of them.
    * Prediction: greedy list construction with the one regressor, no repeated actions.

    Parameters
    ----------
    estimator : scikit-learn regressor, default standardized ``Ridge(alpha=1.0)``
    n_slots : int, default 3
    objective : Objective
    n_rounds : int, default 3
        Aggregation rounds after round 0.
    max_train_actions : int or None, default None
        Examples per environment and slot: that many actions at random (the best one always
        among them), for large libraries.
    random_state : int, RandomState or None
    """

    def __init__(self, estimator=None, *, n_slots: int = 3, objective=None, n_rounds: int = 3,
                 max_train_actions=None, random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.n_rounds = n_rounds
        self.max_train_actions = max_train_actions
        self.random_state = random_state

    def _list_features(self, candidates: np.ndarray, chosen: np.ndarray, n_slots: int) -> np.ndarray:
        """Rows for candidates ``(n, m, d)`` after the chosen ``(n, k, d)``: ``(n*m, 2d + 2)``."""
        n, m, d = candidates.shape
        nearest = np.zeros_like(candidates)
        for j in range(chosen.shape[1]):
            diff = np.abs(candidates - chosen[:, j][:, None, :])
            nearest = diff if j == 0 else np.minimum(nearest, diff, out=nearest)
        flags = np.empty((n, m, 2))
        flags[..., 0] = float(chosen.shape[1] == 0)
        flags[..., 1] = chosen.shape[1] / n_slots
        return np.concatenate([candidates, nearest, flags], axis=2).reshape(n * m, 2 * d + 2)

    def fit(self, F, outcomes):
        outcomes = check_outcomes(outcomes)
        F = check_action_features(F, n_env=outcomes.shape[0], n_actions=outcomes.shape[1])
        n_slots = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        if not (isinstance(self.n_rounds, (int, np.integer)) and self.n_rounds >= 0):
            raise ValueError(
                f"The 'n_rounds' parameter of SCP must be an int >= 0. Got {self.n_rounds!r} "
                "instead."
            )
        ConSeqOptRegressor(max_train_actions=self.max_train_actions)._validate_params()
        self.objective_ = (self.objective or default_objective(outcomes)).prepare(outcomes)
        base = default_regressor() if self.estimator is None else self.estimator
        rng = check_random_state(self.random_state)
        self.n_slots_ = n_slots
        self.n_features_in_ = F.shape[2]
        self.n_actions_ = F.shape[1]
        rows = np.arange(F.shape[0])[:, None]
        inputs, targets = [], []
        rollout = self.objective_.greedy(outcomes, n_slots)  # round 0: the oracle's prefixes
        for round_ in range(self.n_rounds + 1):
            for k in range(n_slots):
                benefit = self.objective_.benefit_matrix(outcomes, rollout[:, :k])
                columns = _training_rows(benefit, self.max_train_actions, rng)
                inputs.append(self._list_features(F[rows, columns], _chosen(F, rollout[:, :k]), n_slots))
                targets.append(benefit[rows, columns].ravel())
            Z, y = np.concatenate(inputs), np.concatenate(targets)
            if np.all(y == y[0]):
                self.estimator_ = ConstantScores(float(y[0])).fit(Z)
            else:
                self.estimator_ = _seeded_clone(base, rng).fit(Z, y)
            self._predictor = _compiled_predict(self.estimator_)
            if round_ < self.n_rounds:  # the next round trains along this policy's own lists
                rollout = self._rollout(F, n_slots)
        return self

    def _rollout(self, F: np.ndarray, n_slots: int) -> np.ndarray:
        lists = np.empty((F.shape[0], n_slots), dtype=np.intp)
        state = _Differences(F, "abs", "min")  # running distance to the nearest chosen action
        first = _first_block_scores(F, [self._predictor])  # the same for every slot
        for slot in range(n_slots):
            lists[:, slot] = _pick(self._scores(state, slot, None if first is None else first[..., 0]),
                                   lists[:, :slot])
            if slot + 1 < n_slots:
                state.add(lists[:, slot])
        return lists

    def _scores(self, state: "_Differences", slot: int, first: np.ndarray | None = None) -> np.ndarray:
        n, n_actions, d = state.F.shape
        flags = np.array([float(slot == 0), slot / self.n_slots_])
        predictor = self._predictor
        if _is_linear(predictor, 2 * d + 2):  # [F, nearest] blocks, the flags are a constant
            return state.linear_scores(predictor.W[:2 * d], flags @ predictor.W[2 * d:] + predictor.b,
                                       first)
        out = np.empty((n, n_actions))
        for start in range(0, n, _CHUNK):
            block = slice(start, start + _CHUNK)
            Fb = state.F[block]
            nearest = state.parts[0][block] if state.parts else np.zeros_like(Fb)
            Z = np.concatenate([Fb, nearest, np.broadcast_to(flags, Fb.shape[:2] + (2,))], axis=2)
            out[block] = np.asarray(self._predictor(Z.reshape(-1, 2 * d + 2)), dtype=float).reshape(Fb.shape[:2])
        return out

    def slot_scores(self, F, lists: np.ndarray, slot: int) -> np.ndarray:
        check_is_fitted(self, "estimator_")
        state = _Differences(np.asarray(F, dtype=float), "abs", "min")
        for j in range(slot):
            state.add(lists[:, j])
        return self._scores(state, slot)

    def predict(self, F, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimator_")
        k = check_predict_slots(n_slots, self.n_slots_, type(self).__name__)
        return self._rollout(_check_predict_features(self, F, k), k)
