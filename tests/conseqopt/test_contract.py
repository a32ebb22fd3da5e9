"""The scikit-learn estimator contract, checked on every estimator of toolbox.conseqopt.

``__init__`` only stores parameters; ``fit`` leaves them untouched and adds only attributes
ending in ``_``, each listed in the docstring's ``Attributes`` section; ``clone`` gives an
unfitted copy that fits to the same lists; a second ``fit`` forgets the first.
"""

import inspect
import re

import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone
from sklearn.tree import DecisionTreeRegressor

from toolbox.conseqopt import (
    SCP,
    ConSeqOptClassifier,
    ConSeqOptRegressor,
    CostSensitiveRegression,
    FixedOrder,
    OnlineSlackRescalingSVM,
    Oracle,
    RandomOrder,
    SortFirstSlot,
    StaticGreedy,
    SuccessRateOrder,
)
from toolbox.conseqopt.cost_sensitive import ConstantScores

RNG = np.random.default_rng(11)
# two data sets of different shapes: a second fit on B must not keep anything from A
DATA = {
    "A": {"X": RNG.normal(size=(40, 5)), "F": RNG.normal(size=(40, 8, 4)),
          "costs": RNG.uniform(1, 40, size=(40, 8))},
    "B": {"X": RNG.normal(size=(30, 3)), "F": RNG.normal(size=(30, 6, 2)),
          "costs": RNG.uniform(1, 40, size=(30, 6))},
}

# name: (unfitted estimator, features it fits on, predict(estimator, data))
ESTIMATORS = {
    "classifier-auto": (ConSeqOptClassifier(n_slots=3, random_state=0), "X", None),
    "classifier-ridge": (ConSeqOptClassifier(None, n_slots=3, random_state=0), "X", None),
    "classifier-svm": (ConSeqOptClassifier(OnlineSlackRescalingSVM(), n_slots=3, random_state=0),
                       "X", None),
    "regressor-concat": (ConSeqOptRegressor(n_slots=3, random_state=0), "F", None),
    "regressor-ridge": (ConSeqOptRegressor(None, n_slots=3, random_state=0), "F", None),
    "regressor-min": (ConSeqOptRegressor(n_slots=3, aggregate="min", max_train_actions=4,
                                         random_state=0), "F", None),
    "regressor-signed-tree": (ConSeqOptRegressor(DecisionTreeRegressor(max_depth=3), n_slots=3,
                                                 difference="signed", random_state=0), "F", None),
    "scp": (SCP(n_slots=3, n_rounds=2, random_state=0), "F", None),
    "sort-first-slot-F": (SortFirstSlot(n_slots=3, random_state=0), "F", None),
    "sort-first-slot-X": (SortFirstSlot(n_slots=3, random_state=0), "X", None),
    "static-greedy": (StaticGreedy(n_slots=3), "X", None),
    "success-rate": (SuccessRateOrder(n_slots=3), "X", None),
    "fixed-order": (FixedOrder(order=[2, 0]), "X", None),
    "random-order": (RandomOrder(n_slots=3, random_state=0), "X", None),
    "oracle": (Oracle(n_slots=3), "X", lambda est, d: est.predict(d["X"], d["costs"])),
    "cost-sensitive-regression": (CostSensitiveRegression(), "X", None),
    "cost-sensitive-regression-tree": (CostSensitiveRegression(DecisionTreeRegressor(max_depth=2)),
                                       "X", None),
    "slack-rescaling-svm": (OnlineSlackRescalingSVM(n_epochs=2, random_state=0), "X", None),
    "constant-scores": (ConstantScores(scores=[0.5, 2.0, 1.0]), "X", None),
}
IDS = list(ESTIMATORS)


def _fit(est, kind, data):
    return est.fit(data[kind], data["costs"])


def _predict(name, est, data):
    _, kind, predict = ESTIMATORS[name]
    return predict(est, data) if predict else est.predict(data[kind])


def _section(cls, title: str) -> list[str]:
    """Names listed in a numpydoc section of ``cls``'s docstring (``name : type`` lines)."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    match = re.search(rf"^{title}\n-{{{len(title)}}}\n(.*?)(?=^\S[^\n]*\n-{{3,}}\n|\Z)", doc,
                      flags=re.S | re.M)
    if match is None:
        return []
    return re.findall(r"^(\w+) :", match.group(1), flags=re.M)


def _fitted_attributes(est, kind, data) -> tuple[set[str], dict]:
    before = dict(vars(est))
    _fit(est, kind, data)
    return set(vars(est)) - set(before), before


@pytest.mark.parametrize("name", IDS)
def test_init_only_stores_parameters(name):
    est = clone(ESTIMATORS[name][0])
    params = est.get_params(deep=False)
    assert vars(est).keys() == params.keys(), "__init__ must store exactly its parameters"
    assert all(vars(est)[k] is v for k, v in params.items())
    assert type(est)._validate_params is BaseEstimator._validate_params, (
        "a private check must not shadow BaseEstimator._validate_params"
    )


@pytest.mark.parametrize("name", IDS)
def test_fit_adds_only_underscored_attributes_and_keeps_parameters(name):
    template, kind, _ = ESTIMATORS[name]
    est = clone(template)
    new, before = _fitted_attributes(est, kind, DATA["A"])
    assert new, "fit learned nothing"
    bad = sorted(a for a in new if not a.endswith("_") or a.startswith("__"))
    assert not bad, f"fitted state without a trailing underscore: {bad}"
    assert all(vars(est)[k] is v for k, v in before.items()), "fit changed a parameter"


@pytest.mark.parametrize("name", IDS)
def test_docstring_lists_parameters_and_fitted_attributes(name):
    template, kind, _ = ESTIMATORS[name]
    est = clone(template)
    new, _ = _fitted_attributes(est, kind, DATA["A"])
    assert set(_section(type(est), "Parameters")) == set(est.get_params(deep=False))
    assert set(_section(type(est), "Attributes")) == new


@pytest.mark.parametrize("name", IDS)
def test_clone_of_a_fitted_estimator_is_unfitted_and_refits_the_same(name):
    template, kind, _ = ESTIMATORS[name]
    est = _fit(clone(template), kind, DATA["A"])
    copy = clone(est)
    assert copy is not est and repr(copy) == repr(est)
    assert vars(copy).keys() == copy.get_params(deep=False).keys(), "clone kept fitted state"
    np.testing.assert_array_equal(_predict(name, _fit(copy, kind, DATA["A"]), DATA["A"]),
                                  _predict(name, est, DATA["A"]))


@pytest.mark.parametrize("name", IDS)
def test_second_fit_on_other_shapes_forgets_the_first(name):
    template, kind, _ = ESTIMATORS[name]
    refit = _fit(_fit(clone(template), kind, DATA["A"]), kind, DATA["B"])
    fresh = _fit(clone(template), kind, DATA["B"])
    assert vars(refit).keys() == vars(fresh).keys()
    for key in ("n_actions_", "n_features_in_", "n_classes_", "n_slots_"):
        assert getattr(refit, key, None) == getattr(fresh, key, None), key
    np.testing.assert_array_equal(_predict(name, refit, DATA["B"]), _predict(name, fresh, DATA["B"]))


@pytest.mark.parametrize("make, features", [
    (lambda **kw: ConSeqOptRegressor(**kw), "F"),
    (lambda **kw: SCP(**kw), "F"),
], ids=["regressor", "scp"])
def test_parameter_errors_name_the_estimator(make, features):
    data = DATA["A"]
    for params, parameter in (({"max_train_actions": 0}, "max_train_actions"),
                              ({"n_slots": 0}, "n_slots")):
        est = make(**params)
        with pytest.raises(ValueError, match=rf"The '{parameter}' parameter of {type(est).__name__} "):
            est.fit(data[features], data["costs"])
