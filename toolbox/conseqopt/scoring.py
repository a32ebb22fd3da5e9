"""Scorers for model selection: the quality of a fitted learner's lists on held-out environments.

A scorer is called as ``scorer(estimator, X, outcomes)`` and returns one number, higher is
better, so that scikit-learn's searches take it as ``scoring=``::

    GridSearchCV(ConSeqOptRegressor(), {"estimator": [...]}, scoring=list_scorer(k=3),
                 cv=KFold(3, shuffle=True, random_state=0)).fit(F, outcomes)
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.utils._param_validation import Interval, InvalidParameterError, validate_params

from toolbox.conseqopt._validation import check_outcomes
from toolbox.conseqopt.metrics import slot_curves
from toolbox.conseqopt.objectives import default_objective

__all__ = ["ListScorer", "list_scorer"]

MEASURES = ("objective", "success", "best_cost")


class ListScorer:
    """``scorer(estimator, X, outcomes)``: a measure of ``estimator.predict(X, n_slots=k)``
    against the true ``outcomes`` of the environments of ``X`` (made by :func:`list_scorer`;
    picklable, unlike a closure)."""

    def __init__(self, k, measure: str, failure_cost):
        self.k, self.measure, self.failure_cost = k, measure, failure_cost

    def __call__(self, estimator, X, outcomes) -> float:
        outcomes = check_outcomes(outcomes)
        success = None
        if self.measure == "success":
            success = self._success(outcomes)
        elif self.measure == "best_cost" and outcomes.dtype == bool:
            raise ValueError("measure='best_cost' needs costs in 'outcomes'. Got boolean "
                             "outcomes; use measure='success' or 'objective'.")
        lists = estimator.predict(X) if self.k is None else estimator.predict(X, n_slots=self.k)
        objective = getattr(estimator, "objective_", None) \
            or default_objective(outcomes).prepare(outcomes)
        curves = slot_curves(lists, outcomes, objective, success)
        if self.measure == "objective":
            return float(curves.value[:, -1].mean())
        if self.measure == "success":
            return float(1.0 - curves.failed[:, -1].mean())
        return -float(curves.best_cost[:, -1].mean())

    def _success(self, outcomes: np.ndarray) -> np.ndarray:
        if self.failure_cost is not None:
            if outcomes.dtype == bool:
                raise ValueError("'failure_cost' applies to costs; 'outcomes' are already "
                                 "success flags. Leave failure_cost=None.")
            return outcomes < self.failure_cost
        if outcomes.dtype != bool:
            raise ValueError("measure='success' needs boolean 'outcomes' (success flags) or a "
                             f"'failure_cost'. Got {outcomes.dtype} outcomes.")
        return outcomes

    def __repr__(self) -> str:
        extra = "" if self.failure_cost is None else f", failure_cost={self.failure_cost!r}"
        return f"list_scorer(k={self.k!r}, measure={self.measure!r}{extra})"


@validate_params(
    {"k": [Interval(Integral, 1, None, closed="left"), None],
     "measure": [str],
     "failure_cost": [Interval(Real, None, None, closed="neither"), None]},
    prefer_skip_nested_validation=True,
)
def list_scorer(k=None, measure="objective", failure_cost=None) -> ListScorer:
    """A scorer of the lists a fitted learner predicts: higher is better.

    Parameters
    ----------
    k : int or None, default None
        Score the first ``k`` slots of every list (``predict(X, n_slots=k)``); None: every
        slot the estimator fills.
    measure : {"objective", "success", "best_cost"}, default "objective"
        ``"objective"``: mean over environments of the estimator's prepared ``objective_``
        (the learners' training objective: :class:`~toolbox.conseqopt.BestCost` or
        :class:`~toolbox.conseqopt.ProbabilityOfSuccess`) of the first ``k`` actions.
        ``"success"``: fraction of environments where one of the first ``k`` actions
        succeeds (boolean outcomes, or costs with ``failure_cost``).
        ``"best_cost"``: minus the mean over environments of the smallest cost among the
        first ``k`` actions.
    failure_cost : float or None, default None
        With ``measure="success"`` on costs: a cost below it is a success (e.g. the
        penalty a failure carries).

    Returns
    -------
    scorer : callable ``scorer(estimator, X, outcomes) -> float``
    """
    if measure not in MEASURES:  # the options in a fixed order (a set's order varies)
        raise InvalidParameterError(
            "The 'measure' parameter of list_scorer must be a str among "
            f"{{{', '.join(map(repr, MEASURES))}}}. Got {measure!r} instead.")
    return ListScorer(k, measure, failure_cost)
