"""Monotonicity, submodularity and the greedy guarantee, on random outcome matrices."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from toolbox.conseqopt import BestCost, ProbabilityOfSuccess

costs = st.integers(1, 6).flatmap(
    lambda n_env: st.integers(2, 6).flatmap(
        lambda n_act: arrays(float, (n_env, n_act), elements=st.floats(0, 50, allow_nan=False))
    )
)
probs = st.integers(1, 6).flatmap(
    lambda n_env: st.integers(2, 6).flatmap(
        lambda n_act: arrays(float, (n_env, n_act), elements=st.floats(0, 1, allow_nan=False))
    )
)
flags = st.integers(1, 6).flatmap(
    lambda n_env: st.integers(2, 6).flatmap(lambda n_act: arrays(bool, (n_env, n_act)))
)
objective_and_outcomes = st.one_of(
    costs.map(lambda c: (BestCost(), c)),
    costs.map(lambda c: (BestCost(normalizer=60.0), c)),
    probs.map(lambda p: (ProbabilityOfSuccess(), p)),
    flags.map(lambda f: (ProbabilityOfSuccess(), f)),
)


def _value(objective, outcomes, seq):
    lists = np.tile(np.asarray(seq, dtype=np.intp), (outcomes.shape[0], 1)).reshape(
        outcomes.shape[0], len(seq)
    )
    return objective.values(outcomes, lists).mean()


@settings(max_examples=150, deadline=None)
@given(objective_and_outcomes, st.data())
def test_monotone_and_submodular(case, data):
    objective, outcomes = case
    n_act = outcomes.shape[1]
    action = st.integers(0, n_act - 1)
    s1 = data.draw(st.lists(action, max_size=3))
    s2 = data.draw(st.lists(action, max_size=3))
    a = data.draw(action)
    f = lambda seq: _value(objective, outcomes, seq)  # noqa: E731
    assert f(s1) <= f(s1 + s2) + 1e-12
    assert f(s2) <= f(s1 + s2) + 1e-12
    assert f(s1 + s2 + [a]) - f(s1 + s2) <= f(s1 + [a]) - f(s1) + 1e-12


@settings(max_examples=150, deadline=None)
@given(objective_and_outcomes)
def test_greedy_gains_never_increase_and_beat_bound(case):
    objective, outcomes = case
    n_act = outcomes.shape[1]
    k = min(3, n_act)
    # greedy on the average over environments, as StaticGreedy / Streeter & Golovin
    chosen, gains = [], []
    for _ in range(k):
        lists = np.tile(np.asarray(chosen, dtype=np.intp), (outcomes.shape[0], 1)).reshape(
            outcomes.shape[0], len(chosen)
        )
        g = objective.marginal_gains(outcomes, lists).mean(axis=0)
        g[chosen] = -np.inf
        chosen.append(int(g.argmax()))
        gains.append(float(g.max()))
    assert all(later <= earlier + 1e-12 for earlier, later in zip(gains, gains[1:]))
    best = max(_value(objective, outcomes, list(s)) for s in itertools.permutations(range(n_act), k))
    assert _value(objective, outcomes, chosen) >= (1 - 1 / np.e) * best - 1e-12


@settings(max_examples=100, deadline=None)
@given(objective_and_outcomes)
def test_loss_matrix_zero_for_best_and_in_unit_interval(case):
    objective, outcomes = case
    prefix = np.zeros((outcomes.shape[0], 1), dtype=np.intp)
    losses = objective.loss_matrix(outcomes, prefix)
    assert np.all(losses >= 0) and np.all(losses <= 1)
    assert np.allclose(losses.min(axis=1), 0)
    gains = objective.benefit_matrix(outcomes, prefix)
    assert np.allclose(gains[:, 0], 0), "an action already in the list adds nothing"


def test_best_cost_is_paper_equation_1():
    costs = np.array([[10.0, 40.0, 20.0]])
    f = BestCost()  # N_o = 40, the largest cost
    assert f.values(costs, np.array([[1]]))[0] == 0.0
    assert f.values(costs, np.array([[1, 2]]))[0] == pytest.approx((40 - 20) / 40)
    assert f.values(costs, np.array([[2, 0]]))[0] == pytest.approx((40 - 10) / 40)
    prepared = f.prepare(costs)
    assert prepared.normalizer == 40.0
    # applied to new data, the training normalizer stays; larger costs score 0
    assert prepared.values(np.array([[80.0, 30.0]]), np.array([[0, 1]]))[0] == pytest.approx(0.25)


def test_probability_of_success_any_and_noisy_or():
    flags = np.array([[False, True, False]])
    f = ProbabilityOfSuccess()
    assert f.values(flags, np.array([[0, 2]]))[0] == 0.0
    assert f.values(flags, np.array([[0, 1]]))[0] == 1.0
    p = np.array([[0.5, 0.5]])
    assert f.values(p, np.array([[0, 1]]))[0] == pytest.approx(0.75)


@pytest.mark.parametrize(
    "objective, outcomes, message",
    [
        (BestCost(), np.array([[1.0, np.nan]]), "'outcomes' must be finite"),
        (BestCost(), np.ones(3), "'outcomes' must have shape (n_environments, n_actions)"),
        (BestCost(normalizer=-1.0), np.ones((2, 2)), "'normalizer' parameter of BestCost"),
        (ProbabilityOfSuccess(), np.array([[2.0]]), "ProbabilityOfSuccess needs 'outcomes' in [0, 1]"),
    ],
    ids=["nan", "rank", "normalizer", "probability-range"],
)
def test_bad_outcomes(objective, outcomes, message):
    import re

    with pytest.raises(ValueError, match=re.escape(message)):
        objective.values(outcomes, np.zeros((np.atleast_2d(outcomes).shape[0], 1), dtype=int))
