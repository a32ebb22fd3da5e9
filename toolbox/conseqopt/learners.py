"""ConSeqOpt: Algorithms 1 and 2 of Dey et al., and the helpers they share with SCP.

Both predict, per environment, an ordered list of ``n_slots`` distinct action indices.
They follow the scikit-learn estimator contract: ``__init__`` only stores parameters, ``fit``
validates and returns ``self``, learned attributes end in ``_`` and a second ``fit`` forgets
the first. By default (``estimator="auto"``) each chooses its base estimator, linear or
trees, by cross-validation on its training environments (:mod:`toolbox.conseqopt.auto`).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, clone
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import HasMethods, StrOptions
from sklearn.utils.validation import check_is_fitted

from toolbox.conseqopt._validation import (
    check_action_features,
    check_context,
    check_max_train_actions,
    check_n_slots,
    check_outcomes,
    check_predict_context,
    check_predict_features,
    check_predict_slots,
)
from toolbox.conseqopt.auto import (
    choose_base,
    classifier_candidates,
    default_regressor,
    regressor_candidates,
)
from toolbox.conseqopt.cost_sensitive import ConstantScores, CostSensitiveRegression
from toolbox.conseqopt.derived import DerivedOnLoad
from toolbox.conseqopt.linear import SlotFeatures, compiled_predict, compiled_scores, first_block_scores
from toolbox.conseqopt.objectives import default_objective

__all__ = [
    "ConSeqOptClassifier",
    "ConSeqOptRegressor",
    "context_action_features",
    "default_regressor",
]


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


def _chosen(F: np.ndarray, lists: np.ndarray) -> np.ndarray:
    """Features of the actions already listed: shape ``(n_env, k, n_features)``."""
    return F[np.arange(F.shape[0])[:, None], lists]


def _start_fit(estimator, F, outcomes):
    """The checks and set-up every per-action learner's ``fit`` starts with: validated ``F`` and
    ``outcomes``, the slot count, the prepared objective (``objective_``), the base regressor
    and the random state."""
    outcomes = check_outcomes(outcomes)
    F = check_action_features(F, n_env=outcomes.shape[0], n_actions=outcomes.shape[1])
    n_slots = check_n_slots(estimator.n_slots, outcomes.shape[1], type(estimator).__name__)
    estimator._check_params()
    estimator.objective_ = (estimator.objective or default_objective(outcomes)).prepare(outcomes)
    base = default_regressor() if estimator.estimator is None else estimator.estimator
    return F, outcomes, n_slots, base, check_random_state(estimator.random_state)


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


class ConSeqOptClassifier(DerivedOnLoad, BaseEstimator):
    """Algorithm 1: one cost-sensitive multi-class classifier per slot.

    Slot ``i`` is trained on the marginal loss matrix ``M_L`` given the actions that the
    *trained* classifiers of slots ``1..i-1`` pick on the training environments (not the
    oracle's), then classifies the training environments to produce the next prefix.
    At prediction time an action already chosen in an earlier slot is never repeated: the
    slot's best-scoring remaining action is taken.

    Parameters
    ----------
    estimator : "auto", cost-sensitive classifier or None, default "auto"
        Anything with ``fit(X, costs)`` and ``decision_function(X)`` (higher is better),
        e.g. :class:`OnlineSlackRescalingSVM`; cloned once per slot. None: the linear
        default, :class:`CostSensitiveRegression` over ``Ridge(alpha=1.0)``. ``"auto"``:
        that linear default or :class:`CostSensitiveRegression` over
        :func:`~toolbox.conseqopt.auto.bounded_extra_trees`, chosen by 3-fold cross-validation
        over the training environments (the objective of the held-out lists at ``n_slots``;
        the trees only when they beat the linear one by more than a standard error) and
        refitted on all of them.
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    random_state : int, RandomState or None
        Seeds every slot's clone of ``estimator`` (and the folds of ``"auto"``; with an int,
        the final fit is the one ``estimator=estimator_`` would give).

    Attributes
    ----------
    estimator_ : cost-sensitive classifier
        The base estimator every slot's classifier is cloned from: ``estimator``, the linear
        default for None, or the candidate ``"auto"`` chose (unfitted).
    cv_results_ : dict or None
        For ``"auto"``: every candidate's held-out scores, as in scikit-learn's searches
        (``candidate``, ``split{j}_test_score``, ``mean_test_score``, ``std_test_score``,
        ``rank_test_score``) and ``chosen``; None when ``estimator`` is given.
    objective_ : Objective
        ``objective`` prepared on the training outcomes (e.g. :class:`BestCost`'s ``N_o``).
    estimators_ : list of cost-sensitive classifiers
        The fitted classifier of every slot (a constant scorer for a slot whose losses are the
        same in every training environment).
    scorers_ : list of callables
        Every slot's ``decision_function``, compiled to one matrix product when it is linear
        (to a vectorized walk for a shallow forest).
    n_actions_ : int
        Number of actions in the training outcomes.
    n_features_in_ : int
        Number of context features seen in ``fit``.
    train_lists_ : ndarray of shape (n_environments, n_slots)
        The lists the trained slots build on the training environments.
    """

    _DERIVED = {"scorers_": ("estimators_", compiled_scores)}
    _parameter_constraints = {
        "estimator": [StrOptions({"auto"}), HasMethods(["fit", "decision_function"]), None],
    }

    def __init__(self, estimator="auto", *, n_slots: int = 3, objective=None, random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.random_state = random_state

    def fit(self, X, outcomes):
        self._validate_params()
        outcomes = check_outcomes(outcomes)
        X = check_context(X, n_env=outcomes.shape[0])
        n_slots = check_n_slots(self.n_slots, outcomes.shape[1], type(self).__name__)
        self.objective_ = (self.objective or default_objective(outcomes)).prepare(outcomes)
        base = CostSensitiveRegression() if self.estimator is None else self.estimator
        rng = check_random_state(self.random_state)
        self.estimator_, self.cv_results_ = choose_base(self, base, X, outcomes,
                                                        classifier_candidates)
        base = self.estimator_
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
        self.scorers_ = [compiled_scores(e) for e in self.estimators_]
        self.n_actions_ = outcomes.shape[1]
        self.n_features_in_ = X.shape[1]
        self.train_lists_ = lists
        return self

    def slot_scores(self, X, lists: np.ndarray, slot: int) -> np.ndarray:
        """Scores of every action for ``slot`` (0-based) given earlier picks; higher is better."""
        check_is_fitted(self, "estimators_")
        return self.scorers_[slot](X)

    def predict(self, X, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimators_")
        k = check_predict_slots(n_slots, len(self.estimators_), type(self).__name__)
        X = check_predict_context(self, X)
        lists = np.empty((len(X), k), dtype=np.intp)
        for slot in range(k):
            lists[:, slot] = _pick(self.scorers_[slot](X), lists[:, :slot])
        return lists


class ConSeqOptRegressor(DerivedOnLoad, BaseEstimator):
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
    estimator : "auto", scikit-learn regressor or None, default "auto"
        Cloned once per slot. None: the linear default, standardized ``Ridge(alpha=1.0)``
        (:func:`default_regressor`). ``"auto"``: that linear default or
        :func:`~toolbox.conseqopt.auto.bounded_extra_trees`, chosen by 3-fold cross-validation
        over the training environments (the objective of the held-out lists at ``n_slots``;
        the trees only when they beat the linear one by more than a standard error) and
        refitted on all of them.
    n_slots : int, default 3
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    difference : {"abs", "signed"}, default "abs"
    aggregate : {"concat", "min"}, default "concat" (the paper's)
    max_train_actions : int or None, default None (all)
    random_state : int, RandomState or None
        Seeds the subsampled training actions and every slot's clone of ``estimator`` (and
        the folds of ``"auto"``; with an int, the final fit is the one
        ``estimator=estimator_`` would give).

    Attributes
    ----------
    estimator_ : regressor
        The base estimator every slot's regressor is cloned from: ``estimator``, the linear
        default for None, or the candidate ``"auto"`` chose (unfitted).
    cv_results_ : dict or None
        For ``"auto"``: every candidate's held-out scores, as in scikit-learn's searches
        (``candidate``, ``split{j}_test_score``, ``mean_test_score``, ``std_test_score``,
        ``rank_test_score``) and ``chosen``; None when ``estimator`` is given.
    objective_ : Objective
        ``objective`` prepared on the training outcomes (e.g. :class:`BestCost`'s ``N_o``).
    estimators_ : list of regressors
        The fitted regressor of every slot (a constant predictor for a slot whose targets never
        vary).
    predictors_ : list of callables
        Every slot's ``predict``, compiled to one matrix product when it is linear (to a
        vectorized walk for a shallow forest).
    n_actions_ : int
        Number of actions in the training outcomes.
    n_features_in_ : int
        Number of features per action seen in ``fit``.
    train_lists_ : ndarray of shape (n_environments, n_slots)
        The lists the trained slots build on the training environments.
    """

    _DERIVED = {"predictors_": ("estimators_", compiled_predict)}
    _parameter_constraints = {
        "estimator": [StrOptions({"auto"}), HasMethods(["fit", "predict"]), None],
    }

    def __init__(self, estimator="auto", *, n_slots: int = 3, objective=None,
                 difference: str = "abs", aggregate: str = "concat", max_train_actions=None,
                 random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.difference = difference
        self.aggregate = aggregate
        self.max_train_actions = max_train_actions
        self.random_state = random_state

    def _slot_features(self, F: np.ndarray) -> SlotFeatures:
        return SlotFeatures(F, self.difference, self.aggregate)

    def _check_params(self) -> None:
        name = type(self).__name__
        if self.difference not in ("abs", "signed"):
            raise ValueError(f"The 'difference' parameter of {name} must be 'abs' or 'signed'. "
                             f"Got {self.difference!r} instead.")
        if self.aggregate not in ("concat", "min"):
            raise ValueError(f"The 'aggregate' parameter of {name} must be 'concat' or 'min'. "
                             f"Got {self.aggregate!r} instead.")
        check_max_train_actions(self.max_train_actions, name)

    def fit(self, F, outcomes):
        self._validate_params()
        F, outcomes, n_slots, base, rng = _start_fit(self, F, outcomes)
        self.estimator_, self.cv_results_ = choose_base(self, base, F, outcomes,
                                                        regressor_candidates)
        base = self.estimator_
        n = F.shape[0]
        rows = np.arange(n)[:, None]
        lists = _empty_lists(n)
        state = self._slot_features(F)
        self.estimators_, self.predictors_ = [], []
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
            self.predictors_.append(compiled_predict(est))
            picks = _pick(state.scores(self.predictors_[slot]), lists)
            lists = _append(lists, picks)
            state.add(picks)
        self.n_actions_ = F.shape[1]
        self.n_features_in_ = F.shape[2]
        self.train_lists_ = lists
        return self

    def slot_scores(self, F, lists: np.ndarray, slot: int) -> np.ndarray:
        """Predicted marginal benefit of every action for ``slot`` (0-based) given ``lists``."""
        check_is_fitted(self, "estimators_")
        state = self._slot_features(np.asarray(F, dtype=float))
        for j in range(slot):
            state.add(lists[:, j])
        return state.scores(self.predictors_[slot])

    def predict(self, F, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimators_")
        k = check_predict_slots(n_slots, len(self.estimators_), type(self).__name__)
        F = check_predict_features(self, F, k)
        lists = np.empty((F.shape[0], k), dtype=np.intp)
        state = self._slot_features(F)
        firsts = first_block_scores(F, self.predictors_[:k])
        for slot in range(k):
            first = None if firsts is None else firsts[..., slot]
            lists[:, slot] = _pick(state.scores(self.predictors_[slot], first), lists[:, :slot])
            if slot + 1 < k:
                state.add(lists[:, slot])
        return lists

