import numpy as np
import pytest

from toolbox.conseqopt import BestCost, Oracle, bootstrap_ci, paired_difference_ci, slot_curves, summarize


def test_slot_curves_known_values():
    costs = np.array([[10.0, 40.0, 20.0], [40.0, 40.0, 5.0]])
    success = costs < 40
    lists = np.array([[1, 2, 0], [0, 1, 2]])
    c = slot_curves(lists, costs, BestCost(normalizer=40.0), success)
    np.testing.assert_allclose(c.best_cost, [[40, 20, 10], [40, 40, 5]])
    np.testing.assert_array_equal(c.failed, [[True, False, False], [True, True, False]])
    np.testing.assert_allclose(c.value, (40 - c.best_cost) / 40)
    # slot 1 of env 0: best available gain 0.75 (action 0), achieved 0
    assert c.regret[0, 0] == pytest.approx(0.75)
    assert c.regret[1, 2] == pytest.approx(0.0)


def test_oracle_has_zero_regret():
    costs = np.random.default_rng(0).uniform(0, 40, size=(50, 10))
    lists = Oracle(n_slots=4).fit(costs, costs).predict(costs, costs)
    assert np.allclose(slot_curves(lists, costs).regret, 0)


def test_bootstrap_ci_brackets_mean_and_shrinks_with_n():
    rng = np.random.default_rng(1)
    small, large = rng.normal(size=50), rng.normal(size=5000)
    m, lo, hi = bootstrap_ci(small)
    assert lo < m < hi
    _, lo2, hi2 = bootstrap_ci(large)
    assert hi2 - lo2 < (hi - lo) / 5
    d, dlo, dhi = paired_difference_ci(large + 1.0, large)
    assert d == pytest.approx(1.0) and dlo == pytest.approx(1.0) and dhi == pytest.approx(1.0)


def test_summarize_counts_failures():
    costs = np.array([[10.0, 40.0], [40.0, 40.0]])
    c = slot_curves(np.array([[1, 0], [0, 1]]), costs, BestCost(), costs < 40)
    s = summarize(c)
    assert s["failures"]["mean"] == [2.0, 1.0]
    assert set(s) == {"value", "regret", "best_cost", "failed", "failures"}
