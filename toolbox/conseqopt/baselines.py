"""Baselines with the learners' fit/predict shape.

Every baseline accepts the same inputs as the learners (context features ``X`` of shape
``(n_environments, n_features)`` or per-action features ``F`` of shape
``(n_environments, n_actions, n_features)``) and returns ``(n_environments, n_slots)``
action indices. Context-free baselines only use the features to count the environments.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from toolbox.conseqopt._validation import (
    check_n_slots,
    check_outcomes,
    check_predict_context,
    check_predict_features,
    check_predict_slots,
)
from toolbox.conseqopt.learners import ConSeqOptClassifier, ConSeqOptRegressor, _pick
from toolbox.conseqopt.objectives import default_objective


class ConstantList:
    """A reference action as a method: the same column in every slot of every list."""

    def __init__(self, column: int, n_slots: int):
        self.column, self.n_slots = column, n_slots

    def fit(self, inputs, outcomes) -> "ConstantList":
        return self

    def predict(self, inputs, n_slots: int | None = None) -> np.ndarray:
        return np.full((len(inputs), n_slots or self.n_slots), self.column, dtype=np.intp)


class OutcomeOracle:
    """:class:`toolbox.conseqopt.Oracle` reading the outcomes as its inputs: greedy on each
    environment's true outcomes (the bound for every learner)."""

    def __init__(self, oracle):
        self.oracle = oracle

    def fit(self, outcomes, training_outcomes) -> "OutcomeOracle":
        self.oracle.fit(outcomes, training_outcomes)  # prepares the objective on training data
        return self

    def predict(self, outcomes, n_slots: int | None = None) -> np.ndarray:
        return self.oracle.predict(outcomes, outcomes, n_slots=n_slots)


__all__ = ["StaticGreedy", "RandomOrder", "SuccessRateOrder", "SortFirstSlot", "Oracle", "FixedOrder"]


def _n_rows(features, n_env: int | None = None) -> int:
    arr = np.asarray(features)
    if arr.ndim not in (2, 3):
        raise ValueError(
            "Features must have shape (n_environments, n_features) or (n_environments, "
            f"n_actions, n_features). Got an array of shape {arr.shape} instead."
        )
    if n_env is not None and arr.shape[0] != n_env:
        raise ValueError(
            f"The features have {arr.shape[0]} rows but 'outcomes' has {n_env}: one row per "
            "environment is expected in both."
        )
    return arr.shape[0]


class _ContextFree(BaseEstimator):
    """A list learned once (``order_``), the same for every environment."""

    def _fit_common(self, features, outcomes):
        outcomes = check_outcomes(outcomes)
        _n_rows(features, outcomes.shape[0])
        n_slots = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.n_actions_ = outcomes.shape[1]
        objective = getattr(self, "objective", None)
        self.objective_ = (objective or default_objective(outcomes)).prepare(outcomes)
        return outcomes, n_slots

    def predict(self, features, n_slots=None) -> np.ndarray:
        check_is_fitted(self, "order_")
        k = check_predict_slots(n_slots, len(self.order_), type(self).__name__)
        return np.tile(self.order_[:k], (_n_rows(features), 1))


class StaticGreedy(_ContextFree):
    """Streeter and Golovin: one list for all environments, greedy on the mean marginal gain.

    Parameters
    ----------
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)

    Attributes
    ----------
    objective_ : Objective
        ``objective`` prepared on the training outcomes.
    order_ : ndarray of shape (n_slots,)
        The list, the same for every environment.
    n_actions_ : int
        Number of actions in the training outcomes.
    """

    def __init__(self, *, n_slots: int = 3, objective=None):
        self.n_slots = n_slots
        self.objective = objective

    def fit(self, features, outcomes):
        outcomes, n_slots = self._fit_common(features, outcomes)
        n = outcomes.shape[0]
        lists = np.empty((n, 0), dtype=np.intp)
        for _ in range(n_slots):
            mean_gain = self.objective_.marginal_gains(outcomes, lists).mean(axis=0)
            pick = _pick(mean_gain[None, :], lists[:1])[0]
            lists = np.column_stack([lists, np.full(n, pick)]).astype(np.intp)
        self.order_ = lists[0]
        return self


class SuccessRateOrder(_ContextFree):
    """Actions by decreasing mean utility on the training data.

    With :class:`ProbabilityOfSuccess` this is the training success rate; with
    :class:`BestCost` the mean absolute benefit ``(N_o - cost) / N_o``.

    Parameters
    ----------
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)

    Attributes
    ----------
    objective_ : Objective
        ``objective`` prepared on the training outcomes.
    order_ : ndarray of shape (n_slots,)
        The list, the same for every environment.
    n_actions_ : int
        Number of actions in the training outcomes.
    """

    def __init__(self, *, n_slots: int = 3, objective=None):
        self.n_slots = n_slots
        self.objective = objective

    def fit(self, features, outcomes):
        outcomes, n_slots = self._fit_common(features, outcomes)
        mean_utility = self.objective_.utilities(outcomes).mean(axis=0)
        self.order_ = np.argsort(-mean_utility, kind="stable")[:n_slots].astype(np.intp)
        return self


class FixedOrder(_ContextFree):
    """A list given by hand (e.g. one reference action), the same for every environment.

    Parameters
    ----------
    order : sequence of int, default (0,)
        Distinct action indices.

    Attributes
    ----------
    order_ : ndarray of shape (len(order),)
        ``order`` checked against the training outcomes.
    n_actions_ : int
        Number of actions in the training outcomes.
    """

    def __init__(self, order=(0,)):
        self.order = order

    def fit(self, features, outcomes):
        outcomes = check_outcomes(outcomes)
        _n_rows(features, outcomes.shape[0])
        order = np.asarray(self.order)
        if (order.ndim != 1 or order.size == 0 or not np.issubdtype(order.dtype, np.integer)
                or order.min() < 0 or order.max() >= outcomes.shape[1]
                or len(set(order.tolist())) != order.size):
            raise ValueError(
                "The 'order' parameter of FixedOrder must be distinct action indices in "
                f"[0, {outcomes.shape[1]}). Got {self.order!r} instead."
            )
        self.n_actions_ = outcomes.shape[1]
        self.order_ = order.astype(np.intp)
        return self


class RandomOrder(BaseEstimator):
    """A uniformly random list of distinct actions per environment.

    The same ``random_state`` gives the same lists for the same environments.

    Parameters
    ----------
    n_slots : int, default 3
    random_state : int, RandomState or None

    Attributes
    ----------
    n_slots_ : int
        Number of slots ``predict`` fills by default.
    n_actions_ : int
        Number of actions in the training outcomes.
    """

    def __init__(self, *, n_slots: int = 3, random_state=None):
        self.n_slots = n_slots
        self.random_state = random_state

    def fit(self, features, outcomes):
        outcomes = check_outcomes(outcomes)
        _n_rows(features, outcomes.shape[0])
        self.n_slots_ = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.n_actions_ = outcomes.shape[1]
        return self

    def predict(self, features, n_slots=None) -> np.ndarray:
        check_is_fitted(self, "n_actions_")
        k = check_predict_slots(n_slots, self.n_slots_, type(self).__name__)
        n = _n_rows(features)
        rng = check_random_state(self.random_state)
        keys = rng.random_sample((n, self.n_actions_))
        return np.argsort(keys, axis=1)[:, :k].astype(np.intp)


class SortFirstSlot(BaseEstimator):
    """The paper's "absolute benefit" baseline: the first slot's scores, sorted.

    Fits a one-slot ConSeqOpt (Algorithm 2 on per-action features ``F``, Algorithm 1 on
    context features ``X``) and returns the ``n_slots`` best-scoring actions: what ConSeqOpt
    would do if every slot maximized the absolute rather than the marginal benefit.

    Parameters
    ----------
    estimator : regressor (per-action features), cost-sensitive classifier (context
        features), "auto" or None, default None
        The one-slot learner's ``estimator``: None is its linear default, ``"auto"`` lets it
        choose by cross-validation (see :class:`ConSeqOptRegressor` /
        :class:`ConSeqOptClassifier`).
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    random_state : int, RandomState or None

    Attributes
    ----------
    first_slot_ : ConSeqOptRegressor or ConSeqOptClassifier
        The fitted one-slot learner whose scores are sorted.
    n_slots_ : int
        Number of slots ``predict`` fills by default.
    objective_ : Objective
        ``objective`` prepared on the training outcomes.
    """

    def __init__(self, estimator=None, *, n_slots: int = 3, objective=None, random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.random_state = random_state

    def fit(self, features, outcomes):
        outcomes = check_outcomes(outcomes)
        rank = np.ndim(features)
        learner = ConSeqOptRegressor if rank == 3 else ConSeqOptClassifier
        self.n_slots_ = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.first_slot_ = learner(
            self.estimator, n_slots=1, objective=self.objective, random_state=self.random_state
        ).fit(features, outcomes)
        self.objective_ = self.first_slot_.objective_
        return self

    def predict(self, features, n_slots=None) -> np.ndarray:
        check_is_fitted(self, "first_slot_")
        k = check_predict_slots(n_slots, self.n_slots_, type(self).__name__)
        first = self.first_slot_
        if isinstance(first, ConSeqOptRegressor):
            features = check_predict_features(first, features, self.n_slots_)
        else:
            features = check_predict_context(first, features, type(self).__name__)
        n = features.shape[0]
        scores = self.first_slot_.slot_scores(features, np.empty((n, 0), dtype=np.intp), 0)
        return np.argsort(-scores, axis=1, kind="stable")[:, :k].astype(np.intp)


class Oracle(BaseEstimator):
    """Greedy on the *true* outcomes of each test environment: the bound for every learner.

    ``predict(features, outcomes)`` needs the outcomes of the environments it lists for; the
    objective is prepared on the training outcomes given to ``fit``.

    Parameters
    ----------
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)

    Attributes
    ----------
    objective_ : Objective
        ``objective`` prepared on the training outcomes.
    n_slots_ : int
        Number of slots ``predict`` fills by default.
    """

    def __init__(self, *, n_slots: int = 3, objective=None):
        self.n_slots = n_slots
        self.objective = objective

    def fit(self, features, outcomes):
        outcomes = check_outcomes(outcomes)
        _n_rows(features, outcomes.shape[0])
        self.n_slots_ = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.objective_ = (self.objective or default_objective(outcomes)).prepare(outcomes)
        return self

    def predict(self, features, outcomes=None, n_slots=None) -> np.ndarray:
        check_is_fitted(self, "objective_")
        k = check_predict_slots(n_slots, self.n_slots_, type(self).__name__)
        if outcomes is None:
            raise ValueError("Oracle.predict needs the true 'outcomes' of the environments.")
        outcomes = check_outcomes(outcomes)
        _n_rows(features, outcomes.shape[0])
        return self.objective_.greedy(outcomes, k)
