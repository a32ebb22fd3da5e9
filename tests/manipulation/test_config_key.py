"""The evaluation key: a field whose switch is off leaves the key alone, whatever its value,
and indeed changes no evaluation; with the switch on it enters the key."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.manipulation.optimize import chomp
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.config_key import INERT_WHILE, NEUTRAL_VALUES, config_for_key
from toolbox.manipulation.seeds.library import straight_line
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT
from toolbox.manipulation.optimize.self_collision import self_collision_pairs

#: per inert field: a value other than its neutral one, and its switch's value when on
OTHER_VALUE = {
    ("optimizer", "stall_improvement"): (0.3, 30),
    ("optimizer", "early_stop_ends"): (True, True),
    ("optimizer", "self_collision_epsilon_m"): (0.05, 1.0),
    ("seeds", "goal_approach_axis"): ([1.0, 0.0, 0.0], 0.05),
}


def _config(values: dict[tuple[str, ...], object]) -> ManipulationConfig:
    data: dict = {"optimizer": {"kind": "chomp"}}
    for (section, leaf), value in values.items():
        data.setdefault(section, {})[leaf] = value
    return ManipulationConfig.model_validate(data)


def test_every_inert_field_has_a_case_here():
    assert set(OTHER_VALUE) == set(INERT_WHILE)


@pytest.mark.parametrize("field", sorted(INERT_WHILE), ids=".".join)
def test_a_field_whose_switch_is_off_leaves_the_key_alone(field):
    switch, off = INERT_WHILE[field]
    value, on = OTHER_VALUE[field]
    assert value != NEUTRAL_VALUES[field] and on != off
    default = config_for_key(_config({switch: off}))
    assert config_for_key(_config({switch: off, field: value})) == default
    switched_on = config_for_key(_config({switch: on}))
    with_value = config_for_key(_config({switch: on, field: value}))
    assert with_value != switched_on and with_value[field[0]][field[1]] == value


@pytest.fixture
def line(known_scene, small_config):
    scene, _ = known_scene
    return straight_line(scene.q_start, scene.q_goal, small_config.seeds.n_waypoints)


def _optimize(line, kin, scene, **options):
    config = ChompConfig(max_iterations=60, **options)
    pairs = self_collision_pairs(DEFAULT_ROBOT) if config.self_collision_weight > 0 else None
    return chomp.optimize(line.waypoints, kin, scene.obstacle_set(), config, self_pairs=pairs)


@pytest.mark.parametrize("field, value, off, on", [
    ("stall_improvement", 0.3, {"stall_iterations": 0, "early_stop": False}, None),
    ("early_stop_ends", True, {"early_stop": False}, None),
    ("self_collision_epsilon_m", 0.3, {"self_collision_weight": 0.0},
     {"self_collision_weight": 1.0}),
], ids=["stall_improvement", "early_stop_ends", "self_collision_epsilon_m"])
def test_an_inert_chomp_field_changes_no_run(known_scene, line, kin, field, value, off, on):
    scene, _ = known_scene
    plain = _optimize(line, kin, scene, **off)
    other = _optimize(line, kin, scene, **off, **{field: value})
    assert np.array_equal(plain.trajectory, other.trajectory)
    assert (plain.iterations, plain.status) == (other.iterations, other.status)
    if on is not None:  # with its switch on the same value does change the run (the
        # stall test's and the ends' rule's effects are the optimizer tests' to show)
        a, b = _optimize(line, kin, scene, **on), _optimize(line, kin, scene, **on, **{field: value})
        assert not np.array_equal(a.trajectory, b.trajectory)


def test_the_goal_axis_without_an_approach_changes_no_seed(small_config):
    from toolbox.manipulation.domain import ManipulationDomain

    other = small_config.model_copy(update={"seeds": small_config.seeds.model_copy(
        update={"goal_approach_axis": [1.0, 0.0, 0.0]})})
    a, b = ManipulationDomain(small_config, 3), ManipulationDomain(other, 3)
    scene = a.environment("train", 0, np.random.SeedSequence(4))
    for sa, sb in zip(a.seeds(scene).library, b.seeds(scene).library, strict=True):
        assert np.array_equal(sa.waypoints, sb.waypoints)
