"""Monotone submodular objectives over ordered lists of actions.

Outcome matrices are the common currency: ``outcomes`` has shape
``(n_environments, n_actions)``. An objective turns them into a *utility* matrix ``U`` with
entries in ``[0, 1]`` and scores a list ``S`` of actions per environment:

* :class:`BestCost` is the paper's Eq. (1): ``f(S) = (N_o - min_{a in S} cost(a)) / N_o``,
  i.e. the largest utility ``u_a = (N_o - cost_a) / N_o`` in the list (0 for the empty list).
* :class:`ProbabilityOfSuccess`: ``f(S) = 1 - prod_{a in S} (1 - p_a)``; with 0/1 success
  flags this is "1 if any action in the list succeeds".

Both are monotone and submodular in the list (a maximum of non-negative utilities and a
noisy-or). Every learner and metric of :mod:`toolbox.conseqopt` uses only the methods of
:class:`Objective`: :meth:`~Objective.values`, :meth:`~Objective.marginal_gains`,
:meth:`~Objective.benefit_matrix` (the paper's ``M_B``) and :meth:`~Objective.loss_matrix`
(the paper's ``M_L``: the best action has loss 0, the others losses in ``[0, 1]``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from toolbox.conseqopt._validation import check_lists, check_outcomes


class Objective(ABC):
    """Base class: subclasses define :meth:`utilities` and how utilities combine."""

    def prepare(self, outcomes) -> "Objective":
        """Return a copy whose data-dependent constants are fixed from ``outcomes``.

        Learners call this in ``fit`` so that the training data fix, e.g., the normalizer of
        :class:`BestCost`; the returned objective is then applied unchanged to new data.
        """
        return self

    @abstractmethod
    def utilities(self, outcomes) -> np.ndarray:
        """Per-action utilities in ``[0, 1]``, shape ``(n_environments, n_actions)``."""

    @abstractmethod
    def _combine(self, value: np.ndarray, utility: np.ndarray) -> np.ndarray:
        """Objective value after appending actions of ``utility`` to lists worth ``value``."""

    # -- generic machinery, shared by every objective ---------------------------------------
    def values(self, outcomes, lists) -> np.ndarray:
        """``f`` of each environment's list: shape ``(n_environments,)``.

        ``lists`` has shape ``(n_environments, k)`` (k may be 0) of action indices.
        """
        curve = self.curve(outcomes, lists)
        return curve[:, -1] if curve.shape[1] else np.zeros(curve.shape[0])

    def curve(self, outcomes, lists) -> np.ndarray:
        """``f`` of the first ``k`` actions of each list for ``k = 1..K``: shape ``(n_env, K)``."""
        U = self.utilities(outcomes)
        lists = check_lists(lists, U.shape)
        value = np.zeros(U.shape[0])
        out = np.empty(lists.shape, dtype=float)
        rows = np.arange(U.shape[0])
        for k in range(lists.shape[1]):
            value = self._combine(value, U[rows, lists[:, k]])
            out[:, k] = value
        return out

    def marginal_gains(self, outcomes, prefix) -> np.ndarray:
        """``f(prefix + <a>) - f(prefix)`` for every action ``a``: shape ``(n_env, n_actions)``.

        Vectorized over environments; an action already in the prefix has gain 0.
        """
        U = self.utilities(outcomes)
        prefix = check_lists(prefix, U.shape)
        value = self.values(outcomes, prefix)[:, None]
        gains = np.maximum(self._combine(value, U) - value, 0.0)
        gains[np.arange(U.shape[0])[:, None], prefix] = 0.0
        return gains

    def benefit_matrix(self, outcomes, prefix) -> np.ndarray:
        """The paper's ``M_B`` for the slot after ``prefix`` (the marginal gains)."""
        return self.marginal_gains(outcomes, prefix)

    def loss_matrix(self, outcomes, prefix) -> np.ndarray:
        """The paper's ``M_L``: best marginal gain minus each action's; 0 for the best action.

        Gains lie in ``[0, 1]``, hence so do the losses; they are not rescaled per row, so a
        loss is exactly the additive error ``epsilon_i`` of the paper's reduction argument.
        """
        gains = self.marginal_gains(outcomes, prefix)
        return gains.max(axis=1, keepdims=True) - gains

    def greedy(self, outcomes, n_slots: int) -> np.ndarray:
        """Greedy list per environment on the true outcomes (ties: lowest index)."""
        U = self.utilities(outcomes)
        lists = np.empty((U.shape[0], 0), dtype=np.intp)
        for _ in range(n_slots):
            gains = self.marginal_gains(outcomes, lists)
            gains[np.arange(U.shape[0])[:, None], lists] = -np.inf
            lists = np.column_stack([lists, gains.argmax(axis=1)])
        return lists

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items())
        return f"{type(self).__name__}({params})"

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and vars(self) == vars(other)

    def __hash__(self) -> int:
        return hash((type(self).__name__, tuple(sorted(vars(self).items()))))


class BestCost(Objective):
    """Eq. (1) of the paper: ``f(S) = (N_o - min cost in S) / N_o``.

    Parameters
    ----------
    normalizer : float or None
        ``N_o``, a positive constant at least as large as the costs. ``None``: the largest
        cost of the data passed to :meth:`prepare` (a learner's training outcomes), or of the
        data scored when the objective was never prepared. Costs above ``N_o`` score 0.
    """

    def __init__(self, normalizer: float | None = None):
        self.normalizer = normalizer

    def _resolve(self, costs: np.ndarray) -> float:
        if self.normalizer is not None:
            if not np.isfinite(self.normalizer) or self.normalizer <= 0:
                raise ValueError(
                    f"The 'normalizer' parameter of BestCost must be a positive finite number. "
                    f"Got {self.normalizer!r} instead."
                )
            return float(self.normalizer)
        largest = float(costs.max()) if costs.size else 0.0
        return largest if largest > 0 else 1.0

    def prepare(self, outcomes) -> "BestCost":
        costs = check_outcomes(outcomes, name="outcomes")
        if costs.size and costs.min() < 0:
            raise ValueError("BestCost needs non-negative costs in 'outcomes'.")
        return BestCost(normalizer=self._resolve(costs))

    def utilities(self, outcomes) -> np.ndarray:
        costs = check_outcomes(outcomes, name="outcomes").astype(float, copy=False)
        n_o = self._resolve(costs)
        return np.clip((n_o - costs) / n_o, 0.0, 1.0)

    def _combine(self, value, utility):
        return np.maximum(value, utility)


class ProbabilityOfSuccess(Objective):
    """``f(S) = 1 - prod_{a in S}(1 - p_a)``: the probability that some action succeeds.

    ``outcomes`` holds success flags (bool or 0/1) or success probabilities in ``[0, 1]``,
    treated as independent across actions.
    """

    def utilities(self, outcomes) -> np.ndarray:
        p = check_outcomes(outcomes, name="outcomes").astype(float, copy=False)
        if p.size and (p.min() < 0 or p.max() > 1):
            raise ValueError(
                "ProbabilityOfSuccess needs 'outcomes' in [0, 1] (success flags or "
                f"probabilities). Got values in [{p.min():g}, {p.max():g}] instead."
            )
        return p

    def _combine(self, value, utility):
        return 1.0 - (1.0 - value) * (1.0 - utility)


def default_objective(outcomes) -> Objective:
    """:class:`ProbabilityOfSuccess` for boolean outcomes, :class:`BestCost` otherwise."""
    return ProbabilityOfSuccess() if np.asarray(outcomes).dtype == bool else BestCost()
