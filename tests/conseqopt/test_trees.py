"""The tree fast path: a shallow forest walked with numpy gives exactly the forest's predict."""

import pickle

import numpy as np
import pytest
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor

from toolbox.conseqopt import ConSeqOptClassifier, ConSeqOptRegressor, CostSensitiveRegression
from toolbox.conseqopt.linear import Negated, compiled_predict, compiled_scores
from toolbox.conseqopt.trees import _MAX_STEPS, ForestPredictor, compiled_forest

RNG = np.random.default_rng(4)


def shallow_trees(**params):
    return ExtraTreesRegressor(n_estimators=20, max_depth=8, min_samples_leaf=5, **params)


Z_TRAIN = RNG.normal(size=(600, 7))
Y_TRAIN = (Z_TRAIN[:, 0] * Z_TRAIN[:, 1] > 0) + 0.1 * RNG.normal(size=600)


def _queries(n_rows):
    """Rows of mixed scales (float32 rounding matters) and some training rows themselves."""
    Q = RNG.normal(size=(n_rows, 7)) * RNG.choice([1e-3, 1.0, 1e3], size=(n_rows, 7))
    Q[: min(5, n_rows)] = Z_TRAIN[: min(5, n_rows)]
    return Q


@pytest.mark.parametrize("forest, targets", [
    (shallow_trees(random_state=0), Y_TRAIN),
    (RandomForestRegressor(n_estimators=7, max_depth=6, random_state=0), Y_TRAIN),
    (ExtraTreesRegressor(n_estimators=5, max_depth=4, random_state=0),
     np.column_stack([Y_TRAIN, Z_TRAIN[:, 2]])),
], ids=["shallow-extra-trees", "random-forest", "multi-output"])
def test_forest_walk_equals_the_forests_predict(forest, targets, monkeypatch):
    forest.fit(Z_TRAIN, targets)
    walk = compiled_predict(forest)
    assert isinstance(walk, ForestPredictor)
    big = _MAX_STEPS // (len(walk.roots) * walk.depth) + 1  # handed to the forest's predict
    for n_rows in (1, 30, big - 1, big):
        Q = _queries(n_rows)
        np.testing.assert_array_equal(walk(Q), forest.predict(Q))
    calls = []
    predict = forest.predict
    monkeypatch.setattr(forest, "predict", lambda Z: calls.append(len(Z)) or predict(Z))
    walk(_queries(30))
    assert calls == [], "a small query is walked, not handed to the forest"
    walk(_queries(big))
    assert calls == [big]


def test_deep_forests_and_other_estimators_keep_their_own_predict():
    deep = ExtraTreesRegressor(n_estimators=3, random_state=0).fit(Z_TRAIN, Y_TRAIN)
    assert max(e.tree_.max_depth for e in deep.estimators_) > 12
    assert compiled_forest(deep) is None and compiled_predict(deep) == deep.predict
    assert compiled_forest(CostSensitiveRegression()) is None


def test_learners_use_the_walk_and_list_as_the_forest_does(grouped):
    train, test = grouped
    regressor = ConSeqOptRegressor(shallow_trees(), n_slots=3, random_state=0)
    regressor.fit(train.F[:60], train.costs[:60])
    assert all(isinstance(p, ForestPredictor) for p in regressor.predictors_)
    fast = np.vstack([regressor.predict(test.F[i:i + 1]) for i in range(40)])
    regressor.predictors_ = [e.predict for e in regressor.estimators_]
    np.testing.assert_array_equal(np.vstack([regressor.predict(test.F[i:i + 1]) for i in range(40)]),
                                  fast)
    classifier = ConSeqOptClassifier(CostSensitiveRegression(shallow_trees()), n_slots=3,
                                     random_state=0).fit(train.X, train.costs)
    for est, scorer in zip(classifier.estimators_, classifier.scorers_):
        assert isinstance(scorer, Negated)
        np.testing.assert_array_equal(scorer(test.X[:7]), est.decision_function(test.X[:7]))
    assert isinstance(compiled_scores(classifier.estimators_[0]), Negated)
    again = pickle.loads(pickle.dumps(classifier))
    np.testing.assert_array_equal(again.predict(test.X), classifier.predict(test.X))
