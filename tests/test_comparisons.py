"""The room a context leaves and the share a method captures, on known answers."""

import numpy as np
import pytest

from toolbox import conseqopt as co
from toolbox.comparisons import MIN_GROUPS, room_captured, versus_fixed_list


def _costs(rng, n=200):
    fixed = 10.0 + rng.normal(0, 1, size=(n, 1)) * np.ones((1, 3))
    oracle = fixed - 6.0
    return fixed, oracle


def test_the_share_captured_is_the_fraction_of_the_oracles_advantage():
    fixed, oracle = _costs(np.random.default_rng(1))
    halfway = fixed - 3.0
    out = room_captured({"fixed": fixed, "half": halfway, "none": fixed.copy(), "worse": fixed + 3.0},
                        "fixed", oracle, 0.95, 400)
    assert out["oracle_gain_percent"] == pytest.approx(list(100 * 6.0 / fixed.mean(axis=0)))
    half = out["methods"]["half"]
    assert half["mean"] == pytest.approx([0.5] * 3)
    assert all(low <= 0.5 <= high for low, high in zip(half["low"], half["high"]))
    assert out["methods"]["none"]["mean"] == pytest.approx([0.0] * 3)
    assert out["methods"]["worse"]["mean"] == pytest.approx([-0.5] * 3)
    assert "fixed" not in out["methods"]


def test_noise_widens_the_interval_of_the_share():
    rng = np.random.default_rng(2)
    fixed, oracle = _costs(rng)
    noisy = fixed - 3.0 + rng.normal(0, 4, size=fixed.shape)
    share = room_captured({"fixed": fixed, "noisy": noisy}, "fixed", oracle, 0.95, 400)["methods"]["noisy"]
    assert all(high - low > 0.1 for low, high in zip(share["low"], share["high"]))


def test_without_room_the_share_is_not_defined():
    fixed = np.full((50, 2), 4.0)
    out = room_captured({"fixed": fixed, "other": fixed - 1.0}, "fixed", fixed.copy(), 0.95, 100)
    assert out["methods"]["other"] == {"mean": [None, None], "low": [None, None], "high": [None, None]}
    assert out["oracle_gain_percent"] == [0.0, 0.0]


@pytest.mark.parametrize("n_groups, shown", [(MIN_GROUPS - 1, False), (MIN_GROUPS, True)])
def test_group_resampled_intervals_need_enough_groups(n_groups, shown):
    rng = np.random.default_rng(3)
    n = 4 * n_groups
    outcomes = rng.uniform(0, 1, size=(n, 6))
    objective = co.BestCost().prepare(outcomes)
    curves = {name: co.slot_curves(np.tile(order, (n, 1)), outcomes, objective)
              for name, order in (("fixed", [0, 1]), ("other", [2, 3]))}
    groups = np.repeat(np.arange(n_groups).astype(str), 4)
    entry = versus_fixed_list(curves, "fixed", groups, 0.95, 200)["methods"]["other"]
    assert ("groups_resampled" in entry["best_cost"]) is shown
    assert len(entry["by_group"]) == n_groups
