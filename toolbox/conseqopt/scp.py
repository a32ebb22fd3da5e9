"""SCP (Ross et al., ICML 2013): one regressor shared by every slot, trained by data aggregation.

It predicts, per environment, an ordered list of ``n_slots`` distinct action indices, and
follows the scikit-learn estimator contract like the ConSeqOpt learners.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from toolbox.conseqopt._validation import check_max_train_actions, check_predict_features, check_predict_slots
from toolbox.conseqopt.cost_sensitive import ConstantScores
from toolbox.conseqopt.learners import _chosen, _pick, _seeded_clone, _start_fit, _training_rows
from toolbox.conseqopt.derived import DerivedOnLoad
from toolbox.conseqopt.linear import CHUNK, SlotFeatures, compiled_predict, first_block_scores, is_linear

__all__ = ["SCP"]


class SCP(DerivedOnLoad, BaseEstimator):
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
    objective : Objective, default :class:`BestCost` (``ProbabilityOfSuccess`` for boolean
        outcomes)
    n_rounds : int, default 3
        Aggregation rounds after round 0.
    max_train_actions : int or None, default None
        Examples per environment and slot: that many actions at random (the best one always
        among them), for large libraries.
    random_state : int, RandomState or None

    Attributes
    ----------
    objective_ : Objective
        ``objective`` prepared on the training outcomes (e.g. :class:`BestCost`'s ``N_o``).
    estimator_ : regressor
        The shared regressor after the last aggregation round (a constant predictor when every
        target is the same).
    predictor_ : callable
        ``estimator_.predict``, compiled to one matrix product when it is linear.
    n_slots_ : int
        Number of slots trained (the longest list ``predict`` fills).
    n_actions_ : int
        Number of actions in the training outcomes.
    n_features_in_ : int
        Number of features per action seen in ``fit``.
    """

    _DERIVED = {"predictor_": ("estimator_", compiled_predict)}

    def __init__(self, estimator=None, *, n_slots: int = 3, objective=None, n_rounds: int = 3,
                 max_train_actions=None, random_state=None):
        self.estimator = estimator
        self.n_slots = n_slots
        self.objective = objective
        self.n_rounds = n_rounds
        self.max_train_actions = max_train_actions
        self.random_state = random_state

    def _check_params(self) -> None:
        name = type(self).__name__
        if not (isinstance(self.n_rounds, (int, np.integer)) and self.n_rounds >= 0):
            raise ValueError(
                f"The 'n_rounds' parameter of {name} must be an int >= 0. Got {self.n_rounds!r} "
                "instead."
            )
        check_max_train_actions(self.max_train_actions, name)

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
        F, outcomes, n_slots, base, rng = _start_fit(self, F, outcomes)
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
            self.predictor_ = compiled_predict(self.estimator_)
            if round_ < self.n_rounds:  # the next round trains along this policy's own lists
                rollout = self._rollout(F, n_slots)
        return self

    def _rollout(self, F: np.ndarray, n_slots: int) -> np.ndarray:
        lists = np.empty((F.shape[0], n_slots), dtype=np.intp)
        state = SlotFeatures(F, "abs", "min")  # running distance to the nearest chosen action
        first = first_block_scores(F, [self.predictor_])  # the same for every slot
        for slot in range(n_slots):
            lists[:, slot] = _pick(self._scores(state, slot, None if first is None else first[..., 0]),
                                   lists[:, :slot])
            if slot + 1 < n_slots:
                state.add(lists[:, slot])
        return lists

    def _scores(self, state: SlotFeatures, slot: int, first: np.ndarray | None = None) -> np.ndarray:
        n, n_actions, d = state.F.shape
        flags = np.array([float(slot == 0), slot / self.n_slots_])
        predictor = self.predictor_
        if is_linear(predictor, 2 * d + 2):  # [F, nearest] blocks, the flags are a constant
            return state.linear_scores(predictor.W[:2 * d], flags @ predictor.W[2 * d:] + predictor.b,
                                       first)
        out = np.empty((n, n_actions))
        for start in range(0, n, CHUNK):
            block = slice(start, start + CHUNK)
            Fb = state.F[block]
            nearest = state.parts[0][block] if state.parts else np.zeros_like(Fb)
            Z = np.concatenate([Fb, nearest, np.broadcast_to(flags, Fb.shape[:2] + (2,))], axis=2)
            out[block] = np.asarray(self.predictor_(Z.reshape(-1, 2 * d + 2)), dtype=float).reshape(Fb.shape[:2])
        return out

    def slot_scores(self, F, lists: np.ndarray, slot: int) -> np.ndarray:
        """Predicted marginal benefit of every action for ``slot`` (0-based) given ``lists``."""
        check_is_fitted(self, "estimator_")
        state = SlotFeatures(np.asarray(F, dtype=float), "abs", "min")
        for j in range(slot):
            state.add(lists[:, j])
        return self._scores(state, slot)

    def predict(self, F, n_slots=None) -> np.ndarray:
        """Ordered lists ``(n_environments, n_slots)``; ``n_slots`` (default: all fitted
        slots) fills only the first slots, the same prefix the full list starts with."""
        check_is_fitted(self, "estimator_")
        k = check_predict_slots(n_slots, self.n_slots_, type(self).__name__)
        return self._rollout(check_predict_features(self, F, k), k)
