"""ConSeqOpt (both algorithms), SCP and the baselines: contract, known answers, bad input."""

import re

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.linear_model import Ridge
from sklearn.neighbors import KNeighborsRegressor
from sklearn.tree import DecisionTreeRegressor

from toolbox.conseqopt import (
    SCP,
    BestCost,
    ConSeqOptClassifier,
    ConSeqOptRegressor,
    CostSensitiveRegression,
    FixedOrder,
    OnlineSlackRescalingSVM,
    Oracle,
    ProbabilityOfSuccess,
    RandomOrder,
    SortFirstSlot,
    StaticGreedy,
    SuccessRateOrder,
    context_action_features,
    default_regressor,
    paired_difference_ci,
    slot_curves,
)
from toolbox.conseqopt.cost_sensitive import plain_slack_svm_iterates

RNG = np.random.default_rng(0)
X_SMALL = RNG.normal(size=(40, 5))
F_SMALL = RNG.normal(size=(40, 8, 4))
COSTS_SMALL = RNG.uniform(1, 40, size=(40, 8))

# (estimator factory, which features) for every method with the fit/predict shape
METHODS = {
    "classifier": (lambda **kw: ConSeqOptClassifier(n_slots=3, **kw), "X"),
    "classifier-svm": (
        lambda **kw: ConSeqOptClassifier(OnlineSlackRescalingSVM(), n_slots=3, **kw), "X"),
    "regressor": (lambda **kw: ConSeqOptRegressor(n_slots=3, **kw), "F"),
    "scp": (lambda **kw: SCP(n_slots=3, **kw), "F"),
    "sort-first-slot": (lambda **kw: SortFirstSlot(n_slots=3, **kw), "F"),
    "static-greedy": (lambda **kw: StaticGreedy(n_slots=3), "X"),
    "success-rate": (lambda **kw: SuccessRateOrder(n_slots=3), "X"),
    "random": (lambda **kw: RandomOrder(n_slots=3, **kw), "X"),
}
FEATURES = {"X": X_SMALL, "F": F_SMALL}


@pytest.mark.parametrize("name", METHODS, ids=list(METHODS))
def test_estimator_contract(name):
    make, kind = METHODS[name]
    features = FEATURES[kind]
    est = make(random_state=3) if "random_state" in make().get_params() else make()
    with pytest.raises(NotFittedError):
        est.predict(features)
    assert repr(clone(est)) == repr(est)  # clone round-trips every parameter
    assert est.fit(features, COSTS_SMALL) is est
    lists = est.predict(features)
    assert lists.shape == (40, 3) and lists.dtype.kind == "i"
    assert all(len(set(row)) == 3 for row in lists.tolist()), "no action repeated in a row"
    again = clone(est).fit(features, COSTS_SMALL).predict(features)
    np.testing.assert_array_equal(lists, again)  # same random_state, same output
    # a second fit forgets the first: refit on other outcomes equals a fresh fit on them
    other = COSTS_SMALL[:, ::-1].copy()
    np.testing.assert_array_equal(
        est.fit(features, other).predict(features), clone(est).fit(features, other).predict(features)
    )


@pytest.mark.parametrize("name", METHODS, ids=list(METHODS))
def test_slot_whose_target_never_varies(name):
    make, kind = METHODS[name]
    features = FEATURES[kind]
    costs = np.tile(np.linspace(1, 8, 8), (40, 1))  # the same outcomes in every environment
    lists = make().fit(features, costs).predict(features)
    assert lists.shape == (40, 3)
    flat = np.full((40, 8), 5.0)  # every action equal: every slot's targets constant
    assert make().fit(features, flat).predict(features).shape == (40, 3)


def test_classifier_reproduces_greedy_oracle_on_training_data():
    # one-hot contexts and a 1-NN regressor represent every slot's losses exactly
    n_env, n_act = 25, 7
    costs = np.random.default_rng(5).uniform(1, 40, size=(n_env, n_act))
    X = np.eye(n_env)
    model = ConSeqOptClassifier(
        CostSensitiveRegression(KNeighborsRegressor(n_neighbors=1)), n_slots=4
    ).fit(X, costs)
    oracle = Oracle(n_slots=4).fit(X, costs).predict(X, costs)
    np.testing.assert_array_equal(model.predict(X), oracle)
    np.testing.assert_array_equal(model.train_lists_, oracle)


def test_regressor_reproduces_greedy_oracle_on_training_data():
    n_env, n_act = 20, 6
    costs = np.random.default_rng(6).uniform(1, 40, size=(n_env, n_act))
    # per-action features that identify (environment, action): a deep tree memorizes them
    F = np.stack(np.meshgrid(np.arange(n_env), np.arange(n_act), indexing="ij"), axis=2)
    model = ConSeqOptRegressor(DecisionTreeRegressor(), n_slots=3, difference="signed").fit(F, costs)
    oracle = Oracle(n_slots=3).fit(F, costs).predict(F, costs)
    np.testing.assert_array_equal(model.predict(F), oracle)


def test_classifier_uses_its_own_earlier_picks_not_the_oracles():
    # a learner that cannot see the context picks the same slot-1 action everywhere; the
    # slot-2 targets must then be the marginal losses after *that* action
    costs = np.array([[1.0, 30.0, 40.0], [40.0, 1.0, 30.0], [40.0, 2.0, 1.0]])
    X = np.zeros((3, 1))
    model = ConSeqOptClassifier(CostSensitiveRegression(Ridge(alpha=1e-9)), n_slots=2).fit(X, costs)
    first = model.train_lists_[0, 0]
    losses = model.objective_.loss_matrix(costs, np.full((3, 1), first))
    oracle_losses = model.objective_.loss_matrix(costs, costs.argmin(axis=1)[:, None])
    scores = model.estimators_[1].decision_function(X)
    # a context-blind ridge predicts the mean loss of each action over the environments
    np.testing.assert_allclose(-scores[0], losses.mean(axis=0), atol=1e-9)
    assert not np.allclose(-scores[0], oracle_losses.mean(axis=0), atol=1e-3)


@pytest.mark.parametrize(
    "learner, kind",
    [(ConSeqOptClassifier(n_slots=3), "X"), (ConSeqOptRegressor(n_slots=3), "F"),
     (SCP(n_slots=3), "F")],
    ids=["classifier", "regressor", "scp"],
)
def test_conseqopt_beats_sort_first_slot_and_static_greedy(grouped, learner, kind):
    train, test = grouped
    objective = BestCost().prepare(train.costs)

    def value_at_3(est):
        lists = est.fit(getattr(train, kind), train.costs).predict(getattr(test, kind))
        return slot_curves(lists, test.costs, objective, test.success).value[:, 2]

    ours = value_at_3(learner)
    for baseline in (SortFirstSlot(n_slots=3), StaticGreedy(n_slots=3)):
        diff, low, high = paired_difference_ci(ours, value_at_3(baseline))
        assert low > 0, f"{type(baseline).__name__}: difference {diff:.3f} CI [{low:.3f}, {high:.3f}]"


def test_regressor_predicts_with_more_actions_than_trained(grouped):
    train, test = grouped
    model = ConSeqOptRegressor(default_regressor(), n_slots=3).fit(train.F, train.costs)
    # five new actions appended to the library: copies of actions 0..4 with other features
    new = test.F[:, :5, :] + np.random.default_rng(9).normal(scale=0.1, size=test.F[:, :5, :].shape)
    F_big = np.concatenate([test.F, new], axis=1)
    lists = model.predict(F_big)
    assert lists.shape == (len(test.F), 3)
    assert lists.max() < 35 and (lists >= 30).any(), "new actions can be chosen"
    assert all(len(set(r)) == 3 for r in lists.tolist())


def test_context_action_features_make_regressor_work_on_contexts(grouped):
    train, test = grouped
    F_train = context_action_features(train.X, train.costs.shape[1])
    assert F_train.shape == (310, 30, 30 * 18)
    # the linear regressor on these features is Algorithm 1's regression reduction
    lists = ConSeqOptRegressor(default_regressor(), n_slots=2).fit(F_train, train.costs).predict(
        context_action_features(test.X, 30)
    )
    assert lists.shape == (600, 2)


def test_boolean_outcomes_default_to_probability_of_success():
    flags = COSTS_SMALL < 15
    model = ConSeqOptClassifier(n_slots=2).fit(X_SMALL, flags)
    assert isinstance(model.objective_, ProbabilityOfSuccess)


def test_fixed_order_and_oracle():
    lists = FixedOrder(order=[2, 0]).fit(X_SMALL, COSTS_SMALL).predict(X_SMALL)
    assert (lists == [2, 0]).all()
    with pytest.raises(ValueError, match="needs the true 'outcomes'"):
        Oracle().fit(X_SMALL, COSTS_SMALL).predict(X_SMALL)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: ConSeqOptClassifier().fit(X_SMALL[:10], COSTS_SMALL),
         "'X' has 10 rows but 'outcomes' has 40"),
        (lambda: ConSeqOptClassifier().fit(X_SMALL, np.where(COSTS_SMALL > 30, np.nan, COSTS_SMALL)),
         "'outcomes' must be finite"),
        (lambda: ConSeqOptClassifier(n_slots=9).fit(X_SMALL, COSTS_SMALL),
         "The 'n_slots' parameter of ConSeqOptClassifier must be <= the number of actions (8). Got 9"),
        (lambda: ConSeqOptClassifier(n_slots=0).fit(X_SMALL, COSTS_SMALL),
         "The 'n_slots' parameter of ConSeqOptClassifier must be an int >= 1. Got 0"),
        (lambda: ConSeqOptRegressor().fit(X_SMALL, COSTS_SMALL),
         "'F' must have shape (n_environments, n_actions, n_features). Got an array of shape (40, 5) (rank 2)"),
        (lambda: ConSeqOptRegressor().fit(F_SMALL[:, :5], COSTS_SMALL),
         "'F' has 5 actions but 'outcomes' has 8"),
        (lambda: ConSeqOptRegressor().fit(F_SMALL, COSTS_SMALL).predict(F_SMALL[:, :, :2]),
         "'F' has 2 features per action but ConSeqOptRegressor was fitted with 4"),
        (lambda: SCP(n_slots=3).fit(F_SMALL, COSTS_SMALL[:, :2]),
         "'F' has 8 actions but 'outcomes' has 2"),
        (lambda: ConSeqOptClassifier().fit(X_SMALL, COSTS_SMALL).predict(X_SMALL[:, :3]),
         "'X' has 3 features but ConSeqOptClassifier was fitted with 5"),
        (lambda: OnlineSlackRescalingSVM(alpha=0).fit(X_SMALL, COSTS_SMALL),
         "The 'alpha' parameter of OnlineSlackRescalingSVM must be > 0.0"),
        (lambda: StaticGreedy().fit(X_SMALL[:3], COSTS_SMALL), "The features have 3 rows"),
    ],
    ids=["rows", "nan", "too-many-slots", "zero-slots", "F-rank", "F-actions",
         "F-features-predict", "scp-actions", "X-features-predict", "svm-alpha", "baseline-rows"],
)
def test_bad_input_names_parameter_and_shape(call, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        call()


def test_svm_learns_a_separable_cost_sensitive_problem():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(300, 2))
    best = (X[:, 0] > 0).astype(int) + 2 * (X[:, 1] > 0).astype(int)  # four quadrants
    costs = np.ones((300, 4))
    costs[np.arange(300), best] = 0.0
    svm = OnlineSlackRescalingSVM(alpha=1e-4, n_epochs=10, random_state=0).fit(X, costs)
    assert (svm.predict(X) == best).mean() > 0.95


@pytest.mark.parametrize("learner", [ConSeqOptRegressor(default_regressor(), n_slots=3),
                                     SCP(n_slots=3, n_rounds=1)], ids=["regressor", "scp"])
def test_compiled_linear_prediction_equals_sklearn(grouped, learner):
    import pickle

    from toolbox.conseqopt.linear import compiled_predict

    train, test = grouped
    learner.fit(train.F, train.costs)
    estimators = getattr(learner, "estimators_", None) or [learner.estimator_]
    for est in estimators:
        Z = np.random.default_rng(0).normal(size=(50, est.n_features_in_))
        np.testing.assert_allclose(compiled_predict(est)(Z), est.predict(Z), rtol=1e-10, atol=1e-10)
    again = pickle.loads(pickle.dumps(learner))
    np.testing.assert_array_equal(again.predict(test.F), learner.predict(test.F))


@pytest.mark.parametrize("estimator", [None, OnlineSlackRescalingSVM(random_state=0)],
                         ids=["regression-reduction", "svm"])
def test_compiled_classifier_scores_equal_decision_function(grouped, estimator):
    train, test = grouped
    model = ConSeqOptClassifier(estimator, n_slots=3).fit(train.X, train.costs)
    for est, scorer in zip(model.estimators_, model.scorers_):
        np.testing.assert_allclose(scorer(test.X), est.decision_function(test.X), rtol=1e-9, atol=1e-9)


def test_regressor_min_aggregate_and_subsampled_training(grouped):
    train, test = grouped
    model = ConSeqOptRegressor(n_slots=5, aggregate="min", max_train_actions=8, random_state=0)
    model.fit(train.F, train.costs)
    assert [e.n_features_in_ for e in model.estimators_] == [17, 34, 34, 34, 34]
    lists = model.predict(test.F)
    assert lists.shape == (600, 5) and all(len(set(r)) == 5 for r in lists.tolist())
    objective = BestCost().prepare(train.costs)
    ours = slot_curves(lists, test.costs, objective, test.success).value[:, 2]
    static = slot_curves(StaticGreedy(n_slots=3).fit(train.F, train.costs).predict(test.F),
                         test.costs, objective, test.success).value[:, 2]
    assert paired_difference_ci(ours, static)[1] > 0
    with pytest.raises(ValueError, match="'aggregate' parameter of ConSeqOptRegressor"):
        ConSeqOptRegressor(aggregate="max").fit(train.F, train.costs)


@pytest.mark.parametrize("name", METHODS, ids=list(METHODS))
def test_predict_fills_a_prefix_of_the_full_list(name):
    make, kind = METHODS[name]
    features = FEATURES[kind]
    est = make(random_state=3) if "random_state" in make().get_params() else make()
    full = est.fit(features, COSTS_SMALL).predict(features)
    for k in (1, 2, 3):
        np.testing.assert_array_equal(est.predict(features, n_slots=k), full[:, :k])
    for bad in (0, 4, True, 1.5):
        with pytest.raises(ValueError, match=re.escape("'n_slots' argument of")):
            est.predict(features, n_slots=bad)


def test_oracle_predict_prefix():
    oracle = Oracle(n_slots=3).fit(X_SMALL, COSTS_SMALL)
    full = oracle.predict(X_SMALL, COSTS_SMALL)
    np.testing.assert_array_equal(oracle.predict(X_SMALL, COSTS_SMALL, n_slots=2), full[:, :2])


@pytest.mark.parametrize("learner", [
    ConSeqOptRegressor(default_regressor(), n_slots=6, random_state=0),
    ConSeqOptRegressor(default_regressor(), n_slots=6, aggregate="min", random_state=0),
    ConSeqOptRegressor(default_regressor(), n_slots=6, difference="signed", random_state=0),
    SCP(n_slots=6, n_rounds=1, random_state=0),
], ids=["concat", "min", "signed", "scp"])
def test_blockwise_linear_scores_equal_scoring_the_concatenated_rows(grouped, learner):
    """The fast path (a linear predictor applied part by part, the F part of every slot
    computed at once) lists exactly what the predictor gives on the concatenated rows."""
    train, test = grouped
    learner.fit(train.F, train.costs)
    fast = learner.predict(test.F)
    slow = clone(learner).fit(train.F, train.costs)
    if isinstance(slow, SCP):
        slow.predictor_ = slow.estimator_.predict  # not a LinearPredictor: generic path
    else:
        slow.predictors_ = [e.predict for e in slow.estimators_]
    np.testing.assert_array_equal(slow.predict(test.F), fast)


@pytest.mark.parametrize("alpha, eta0", [(1e-3, 0.5), (0.5, 1.5), (1.0, 0.9999999), (1.0, 1.0)],
                         ids=["default", "strong-regularization", "scale-folded",
                              "first-step-zeroes-w"])
def test_lazy_svm_updates_equal_the_plain_form(alpha, eta0):
    svm = OnlineSlackRescalingSVM(alpha=alpha, n_epochs=3, eta0=eta0, random_state=4)
    svm.fit(X_SMALL, COSTS_SMALL)
    coef, intercept = plain_slack_svm_iterates(X_SMALL, COSTS_SMALL, alpha, 3, eta0, 4)
    np.testing.assert_allclose(svm.coef_, coef, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(svm.intercept_, intercept, rtol=1e-7, atol=1e-9)
