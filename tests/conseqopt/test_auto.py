"""estimator="auto" (the learners choose linear or trees by cross-validation) and list_scorer."""

import pickle
import re

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import Pipeline

from toolbox.conseqopt import (
    ConSeqOptClassifier,
    ConSeqOptRegressor,
    CostSensitiveRegression,
    InteractionProblem,
    SortFirstSlot,
    default_regressor,
    list_scorer,
)
from toolbox.conseqopt.auto import AUTO_FOLDS, bounded_extra_trees


def regressor_interaction(n_env, seed):
    """12 actions: action ``a`` works when context feature ``a % 6`` exceeds 0.5 in the
    direction of its sign (+ for ``a < 6``). ``F[e, a]`` is the action's code and the context,
    so only their product tells which action works: a linear score ranks every environment's
    actions alike."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_env, 6))
    feature, sign = np.arange(12) % 6, np.where(np.arange(12) < 6, 1.0, -1.0)
    works = sign * X[:, feature] > 0.5
    code = np.column_stack([np.eye(6)[feature], sign])
    F = np.concatenate([np.broadcast_to(code, (n_env, 12, 7)),
                        np.broadcast_to(X[:, None, :], (n_env, 12, 6))], axis=2)
    return F, works


def regressor_linear(n_env, seed):
    """8 actions whose cost is linear in their own features."""
    rng = np.random.default_rng(seed)
    F = rng.normal(size=(n_env, 8, 5))
    noise = 0.3 * rng.normal(size=(n_env, 8))
    return F, np.clip(10 + 2 * F @ np.array([1.0, -0.5, 0.8, 0.3, -1.0]) + noise, 0, None)


PAIRS = [(0, 1), (0, 2), (1, 2), (2, 3), (1, 3), (0, 3)]


def classifier_interaction(n_env, seed):
    """12 actions: action ``a`` works when the product of its pair of context features has
    its sign and exceeds 0.3 (an exclusive or of signs, which no linear cost model fits)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_env, 4))
    products = np.column_stack([X[:, i] * X[:, j] for i, j in PAIRS])
    sign = np.where(np.arange(12) < 6, 1.0, -1.0)
    return X, sign * products[:, np.arange(12) % 6] > 0.3


def classifier_linear(n_env, seed):
    """8 actions whose cost is linear in the context."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_env, 4))
    W = np.random.default_rng(100).normal(size=(4, 8))
    return X, np.clip(10 + 2 * X @ W + 0.3 * rng.normal(size=(n_env, 8)), 0, None)


def _is_trees(est) -> bool:
    inner = est.regressor if isinstance(est, CostSensitiveRegression) else est
    return isinstance(inner, ExtraTreesRegressor)


def _is_linear(est) -> bool:
    if isinstance(est, CostSensitiveRegression):
        return est.regressor is None  # the classifier's linear default: Ridge(alpha=1.0)
    return isinstance(est, Pipeline) and repr(est) == repr(default_regressor())


CASES = {
    "regressor-interaction": (ConSeqOptRegressor, regressor_interaction, 60, _is_trees),
    "regressor-linear": (ConSeqOptRegressor, regressor_linear, 60, _is_linear),
    "classifier-interaction": (ConSeqOptClassifier, classifier_interaction, 150, _is_trees),
    "classifier-linear": (ConSeqOptClassifier, classifier_linear, 60, _is_linear),
}


@pytest.mark.parametrize("random_state", [0, 1])
@pytest.mark.parametrize("case", CASES)
def test_auto_picks_trees_for_interactions_and_linear_for_linear_problems(case, random_state):
    learner, make, n_env, expected = CASES[case]
    features, outcomes = make(n_env, seed=10 + random_state)
    model = learner(n_slots=2, random_state=random_state).fit(features, outcomes)
    assert expected(model.estimator_), model.cv_results_
    kinds = {"extra_trees": _is_trees, "ridge": _is_linear}
    chosen = [name for name, c in zip(model.cv_results_["candidate"], model.cv_results_["chosen"]) if c]
    assert kinds[chosen[0]] is expected
    assert type(model.estimators_[0]) is type(model.estimator_)  # the slots fit clones of it


@pytest.mark.parametrize("case", ["regressor-interaction", "classifier-interaction"])
def test_auto_lists_better_than_the_linear_default_on_interactions(case):
    learner, make, n_env, _ = CASES[case]
    features, outcomes = make(n_env, seed=10)
    test_features, test_outcomes = make(400, seed=99)
    success = list_scorer(measure="success")
    auto = learner(n_slots=2, random_state=0).fit(features, outcomes)
    linear = learner(None, n_slots=2, random_state=0).fit(features, outcomes)
    assert success(auto, test_features, test_outcomes) > success(linear, test_features, test_outcomes) + 0.15


@pytest.mark.parametrize("case", ["regressor-interaction", "classifier-interaction"])
def test_auto_is_reproducible_and_its_final_fit_is_the_chosen_estimators(case):
    learner, make, n_env, _ = CASES[case]
    features, outcomes = make(n_env, seed=10)
    first = learner(n_slots=2, random_state=3).fit(features, outcomes)
    second = learner(n_slots=2, random_state=3).fit(features, outcomes)
    assert first.cv_results_.keys() == second.cv_results_.keys()
    for key, value in first.cv_results_.items():
        np.testing.assert_array_equal(value, second.cv_results_[key], err_msg=key)
    assert repr(first.estimator_) == repr(second.estimator_)
    np.testing.assert_array_equal(first.predict(features), second.predict(features))
    explicit = learner(first.estimator_, n_slots=2, random_state=3).fit(features, outcomes)
    assert explicit.cv_results_ is None and explicit.estimator_ is first.estimator_
    np.testing.assert_array_equal(explicit.predict(features), first.predict(features))


def test_cv_results_hold_every_candidates_fold_scores():
    features, outcomes = regressor_interaction(60, seed=10)
    results = ConSeqOptRegressor(n_slots=2, random_state=0).fit(features, outcomes).cv_results_
    assert results["candidate"] == ["ridge", "extra_trees"]
    split = np.column_stack([results[f"split{j}_test_score"] for j in range(AUTO_FOLDS)])
    assert split.shape == (2, AUTO_FOLDS) and np.all((split >= 0) & (split <= 1))
    np.testing.assert_allclose(results["mean_test_score"], split.mean(axis=1))
    np.testing.assert_allclose(results["std_test_score"], split.std(axis=1))
    assert results["rank_test_score"].tolist() == [2, 1]
    assert results["chosen"].tolist() == [False, True]


def test_one_standard_error_rule_keeps_the_linear_candidate_on_a_near_tie(monkeypatch):
    # trees a hair better on average but within one standard error: the linear one stays
    import toolbox.conseqopt.auto as auto

    fold_scores = iter([0.60, 0.61, 0.70, 0.70, 0.80, 0.80])  # (ridge, trees) per fold
    monkeypatch.setattr(auto, "list_scorer", lambda **kw: lambda *a: next(fold_scores))
    features, outcomes = regressor_linear(30, seed=1)
    model = ConSeqOptRegressor(n_slots=2, random_state=0).fit(features, outcomes)
    assert model.cv_results_["mean_test_score"][1] > model.cv_results_["mean_test_score"][0]
    assert model.cv_results_["chosen"].tolist() == [True, False] and _is_linear(model.estimator_)


def test_explicit_and_none_estimators_keep_todays_behaviour():
    features, outcomes = regressor_linear(40, seed=1)
    none = ConSeqOptRegressor(None, n_slots=3, random_state=0).fit(features, outcomes)
    ridge = ConSeqOptRegressor(default_regressor(), n_slots=3, random_state=0).fit(features, outcomes)
    assert none.cv_results_ is None and _is_linear(none.estimator_)
    np.testing.assert_array_equal(none.predict(features), ridge.predict(features))
    X, costs = classifier_linear(40, seed=1)
    model = ConSeqOptClassifier(None, n_slots=3).fit(X, costs)
    assert model.cv_results_ is None and _is_linear(model.estimator_)


def test_sort_first_slot_passes_auto_to_its_one_slot_learner():
    features, works = regressor_interaction(60, seed=10)
    model = SortFirstSlot("auto", n_slots=2, random_state=0).fit(features, works)
    assert _is_trees(model.first_slot_.estimator_)
    assert SortFirstSlot(n_slots=2).fit(features, works).first_slot_.cv_results_ is None


def test_params_clone_and_pickle_round_trip():
    est = ConSeqOptRegressor(n_slots=2, random_state=0)
    assert est.get_params()["estimator"] == "auto"
    assert ConSeqOptClassifier().get_params()["estimator"] == "auto"
    trees = bounded_extra_trees()
    assert clone(est).set_params(estimator=trees).get_params()["estimator"] is trees
    features, outcomes = regressor_interaction(60, seed=10)
    fitted = clone(est).fit(features, outcomes)
    copy = clone(fitted)
    assert copy.get_params()["estimator"] == "auto" and not hasattr(copy, "cv_results_")
    again = pickle.loads(pickle.dumps(fitted))
    np.testing.assert_array_equal(again.predict(features), fitted.predict(features))


@pytest.mark.parametrize("learner, features, message", [
    (ConSeqOptRegressor("trees"), np.zeros((10, 5, 3)),
     "The 'estimator' parameter of ConSeqOptRegressor must be a str among {'auto'}, an object "
     "implementing 'fit' and 'predict' or None. Got 'trees' instead."),
    (ConSeqOptClassifier(default_regressor()), np.zeros((10, 3)),
     "The 'estimator' parameter of ConSeqOptClassifier must be a str among {'auto'}, an object "
     "implementing 'fit' and 'decision_function' or None. Got Pipeline("),
], ids=["unknown-string", "regressor-for-classifier"])
def test_bad_estimators_are_named(learner, features, message):
    outcomes = np.random.default_rng(0).uniform(1, 9, size=(features.shape[0], 5))
    with pytest.raises(ValueError, match=re.escape(message)):
        learner.fit(features, outcomes)


# --- list_scorer ---------------------------------------------------------------------------
def test_scorer_values_equal_the_metrics_computed_by_hand():
    features, costs = regressor_linear(40, seed=1)
    test_features, test_costs = regressor_linear(30, seed=2)
    model = ConSeqOptRegressor(None, n_slots=3).fit(features, costs)
    lists = model.predict(test_features)
    listed = test_costs[np.arange(30)[:, None], lists]
    assert list_scorer(k=2, measure="best_cost")(model, test_features, test_costs) == \
        pytest.approx(-listed[:, :2].min(axis=1).mean(), rel=1e-12)
    failure_cost = float(np.median(test_costs))
    assert list_scorer(k=3, measure="success", failure_cost=failure_cost)(
        model, test_features, test_costs) == (listed < failure_cost).any(axis=1).mean()
    n_o = costs.max()  # BestCost prepared on the training costs
    expected = np.clip((n_o - listed.min(axis=1)) / n_o, 0, 1).mean()
    assert list_scorer()(model, test_features, test_costs) == pytest.approx(expected, rel=1e-12)
    flags, test_flags = costs < failure_cost, test_costs < failure_cost
    model = ConSeqOptRegressor(None, n_slots=2).fit(features, flags)
    hits = test_flags[np.arange(30)[:, None], model.predict(test_features)].any(axis=1).mean()
    assert list_scorer(measure="success")(model, test_features, test_flags) == hits
    assert list_scorer(measure="objective")(model, test_features, test_flags) == pytest.approx(hits)


@pytest.mark.parametrize("kwargs, outcomes_kind, message", [
    ({"measure": "success"}, "costs",
     "measure='success' needs boolean 'outcomes' (success flags) or a 'failure_cost'. Got "
     "float64 outcomes."),
    ({"measure": "best_cost"}, "flags",
     "measure='best_cost' needs costs in 'outcomes'. Got boolean outcomes"),
    ({"measure": "success", "failure_cost": 10.0}, "flags",
     "'failure_cost' applies to costs; 'outcomes' are already success flags."),
    ({"k": 4}, "costs",
     "The 'n_slots' argument of ConSeqOptRegressor.predict must be None or an int in [1, 3]"),
])
def test_scorer_errors_name_the_problem(kwargs, outcomes_kind, message):
    features, costs = regressor_linear(20, seed=1)
    outcomes = costs if outcomes_kind == "costs" else costs < 10
    model = ConSeqOptRegressor(None, n_slots=3).fit(features, outcomes)
    with pytest.raises(ValueError, match=re.escape(message)):
        list_scorer(**kwargs)(model, features, outcomes)


@pytest.mark.parametrize("kwargs, message", [
    ({"k": 0}, "The 'k' parameter of list_scorer must be an int in the range [1, inf) or None. "
               "Got 0 instead."),
    ({"measure": "sucess"}, "The 'measure' parameter of list_scorer must be a str among "
                            "{'objective', 'success', 'best_cost'}. Got 'sucess' instead."),
    ({"failure_cost": "40"}, "The 'failure_cost' parameter of list_scorer must be a float"),
    ({"measure": 3}, "The 'measure' parameter of list_scorer must be an instance of 'str'"),
])
def test_scorer_parameters_are_checked(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        list_scorer(**kwargs)


def test_grid_search_over_estimators_finds_the_trees_on_interactions():
    features, works = regressor_interaction(60, seed=10)
    search = GridSearchCV(
        ConSeqOptRegressor(n_slots=2, random_state=0),
        {"estimator": [default_regressor(), bounded_extra_trees()]},
        scoring=list_scorer(k=2, measure="success"), cv=KFold(3, shuffle=True, random_state=0),
        error_score="raise",
    ).fit(features, works)
    assert isinstance(search.best_params_["estimator"], ExtraTreesRegressor)
    linear, trees = search.cv_results_["mean_test_score"]
    assert trees > linear + 0.15
    assert search.best_estimator_.cv_results_ is None  # refitted with the estimator given
    assert search.predict(features).shape == (60, 2)
    assert repr(search.scorer_) == "list_scorer(k=2, measure='success')"


def test_grid_search_over_slots_prefers_the_longest_list():
    features, works = regressor_interaction(60, seed=10)
    search = GridSearchCV(
        ConSeqOptRegressor(None, random_state=0), {"n_slots": [1, 2, 3]},
        scoring=list_scorer(measure="success"), cv=KFold(3, shuffle=True, random_state=0),
        error_score="raise",
    ).fit(features, works)
    assert search.best_params_ == {"n_slots": 3}
    assert np.all(np.diff(search.cv_results_["mean_test_score"]) > 0)


def test_interaction_problem_hides_which_action_works_in_a_product():
    problem = InteractionProblem(n_actions=10, n_keys=3, n_features=11, threshold=0.3)
    sample = problem.sample(200, random_state=0)
    assert sample.X.shape == (200, 5) and sample.F.shape == (200, 10, 11)
    np.testing.assert_array_equal(sample.F[:, :, 6:], np.broadcast_to(sample.X[:, None], (200, 10, 5)))
    assert (sample.F[0, :, :6].sum(axis=1) == 1).all()  # one code column per action
    pointing = problem.signs * sample.X[:, problem.keys] > 0.3
    assert not (sample.success & ~pointing).any() and 0.5 < sample.success[pointing].mean() < 1
    np.testing.assert_array_equal(sample.costs == 40.0, ~sample.success)
    with pytest.raises(ValueError, match=re.escape("'n_features' must be >= 3 * n_keys = 9")):
        InteractionProblem(n_keys=3, n_features=8)


@pytest.mark.parametrize("learner", [ConSeqOptRegressor(n_slots=2), ConSeqOptClassifier(n_slots=2)], ids=str)
def test_with_fewer_environments_than_folds_auto_takes_the_linear_candidate(learner):
    rng = np.random.default_rng(0)
    features = rng.normal(size=(2, 5, 3)) if isinstance(learner, ConSeqOptRegressor) else rng.normal(size=(2, 3))
    fitted = learner.fit(features, rng.uniform(1, 9, size=(2, 5)))
    assert fitted.cv_results_["candidate"][int(np.argmax(fitted.cv_results_["chosen"]))] == "ridge"
    assert np.isnan(fitted.cv_results_["mean_test_score"]).all()
    assert fitted.predict(features).shape == (2, 2)
