"""``estimator="auto"``: a ConSeqOpt learner chooses its base estimator by cross-validation.

The candidates are few and small, simplest first: the linear default and
:func:`bounded_extra_trees`. Each is scored on :data:`AUTO_FOLDS` folds of the training
environments by the objective of the lists it predicts for the held-out fold
(:func:`~toolbox.conseqopt.scoring.list_scorer` with ``measure="objective"``, at every slot
the learner fills). The one-standard-error rule picks: the first candidate whose mean score is
within one standard error (over the folds) of the best mean, so trees are taken only where they
list clearly better than the linear model, which is cheaper to fit and to query. The learner
then fits the chosen candidate on all its training environments.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import clone
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.linear_model import Ridge
from sklearn.model_selection import KFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import check_random_state

from toolbox.conseqopt.cost_sensitive import CostSensitiveRegression
from toolbox.conseqopt.scoring import list_scorer

__all__ = [
    "AUTO_FOLDS",
    "bounded_extra_trees",
    "choose_base",
    "classifier_candidates",
    "default_regressor",
    "regressor_candidates",
    "select_estimator",
]

AUTO_FOLDS = 3


def default_regressor():
    """Standardized ridge regression: the default squared-loss regressor of every slot."""
    return make_pipeline(StandardScaler(), Ridge(alpha=1.0))


def bounded_extra_trees() -> ExtraTreesRegressor:
    """The tree candidate of ``"auto"``: 20 extremely randomized trees at most 8 deep with at
    least 5 samples per leaf (at most 20 * 511 nodes, whatever the data)."""
    return ExtraTreesRegressor(n_estimators=20, max_depth=8, min_samples_leaf=5, n_jobs=1)


def regressor_candidates() -> dict:
    """The candidates of :class:`~toolbox.conseqopt.ConSeqOptRegressor`'s ``"auto"``."""
    return {"ridge": default_regressor(), "extra_trees": bounded_extra_trees()}


def classifier_candidates() -> dict:
    """The candidates of :class:`~toolbox.conseqopt.ConSeqOptClassifier`'s ``"auto"``."""
    return {"ridge": CostSensitiveRegression(),
            "extra_trees": CostSensitiveRegression(bounded_extra_trees())}


def choose_base(learner, base, features, outcomes, candidates) -> tuple[object, dict | None]:
    """``base`` and no results, or for ``estimator="auto"`` the cross-validated choice among
    ``candidates()`` and its results (:func:`select_estimator`)."""
    if isinstance(learner.estimator, str):  # "auto", the only string _validate_params admits
        return select_estimator(learner, features, outcomes, candidates())
    return base, None


def select_estimator(learner, features, outcomes, candidates: dict) -> tuple[object, dict]:
    """The candidate that cross-validates best for ``learner``, and every candidate's scores.

    ``learner`` has validated ``features`` and ``outcomes`` and prepared its ``objective_``;
    every fold fit is a clone of it with one candidate as its estimator and that prepared
    objective, so the folds score the lists as the final fit will be scored. The folds (shuffled
    environments) and the fold fits are seeded by one draw from ``learner.random_state``.

    Returns
    -------
    estimator : the chosen candidate, unfitted
    cv_results : dict
        ``candidate`` (names), ``split{j}_test_score``, ``mean_test_score``, ``std_test_score``
        and ``rank_test_score`` (by mean, 1 = best; equal means share a rank), as in
        scikit-learn's searches, and ``chosen`` (True for the chosen candidate: the first whose
        mean is at least the best mean minus ``std_test_score / sqrt(folds - 1)`` of the
        best, the standard error of its mean). With fewer than :data:`AUTO_FOLDS` environments
        nothing can be held out: the first (simplest, linear) candidate is chosen and the scores
        are NaN.
    """
    n_env = outcomes.shape[0]
    names = list(candidates)
    if n_env < AUTO_FOLDS:  # too few environments to hold any out: the simplest candidate
        nan = np.full(len(names), np.nan)
        results = {"candidate": names, **{f"split{j}_test_score": nan for j in range(AUTO_FOLDS)},
                   "mean_test_score": nan, "std_test_score": nan,
                   "rank_test_score": np.ones(len(names), dtype=np.int32),
                   "chosen": np.arange(len(names)) == 0}
        return candidates[names[0]], results
    seed = int(check_random_state(learner.random_state).randint(np.iinfo(np.int32).max))
    folds = KFold(AUTO_FOLDS, shuffle=True, random_state=seed).split(np.zeros(n_env))
    scorer = list_scorer(measure="objective")
    scores = np.empty((len(names), AUTO_FOLDS))
    for j, (train, held) in enumerate(folds):
        for i, name in enumerate(names):
            model = clone(learner).set_params(estimator=candidates[name],
                                              objective=learner.objective_, random_state=seed)
            model.fit(features[train], outcomes[train])
            scores[i, j] = scorer(model, features[held], outcomes[held])
    means = scores.mean(axis=1)
    results = {"candidate": names}
    results.update({f"split{j}_test_score": scores[:, j] for j in range(AUTO_FOLDS)})
    results["mean_test_score"] = means
    results["std_test_score"] = scores.std(axis=1)
    results["rank_test_score"] = 1 + (means[None, :] > means[:, None]).sum(axis=1).astype(np.int32)
    best = int(np.argmax(means))
    standard_error = results["std_test_score"][best] / np.sqrt(AUTO_FOLDS - 1)
    chosen = int(np.argmax(means >= means[best] - standard_error))  # the first within it
    results["chosen"] = np.arange(len(names)) == chosen
    return candidates[names[chosen]], results
