"""Terrain regimes: regions repainted as streets, blocks, posts or left open."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from tests.navigation.helpers import small_config
from toolbox.navigation.domain import NavigationDomain
from toolbox.navigation.maps import MAP_STREAM, seed_sequence
from toolbox.navigation.terrain import generate_map

KINDS = [{"kind": "open"},
         {"kind": "streets", "ground": "woods", "street": "road", "spacing_m": 8.0, "width_m": 1.5},
         {"kind": "blocks", "ground": "grass", "block": "building", "block_m": 4.0, "corridor_m": 2.0},
         {"kind": "posts", "ground": "brush", "post": "water", "radius_m": 1.0, "spacing_m": 4.0}]


def _config(kinds=KINDS, size=128):
    return small_config(map={"kind": "procedural", "size_cells": size,
                             "regimes": {"region_size_m": 16.0, "kinds": kinds}})


def _map(config, index=0):
    return generate_map(config.map, config.terrain_classes, seed_sequence(7, MAP_STREAM, 1, index))


def test_every_regime_paints_its_region_and_open_regions_keep_the_procedural_terrain():
    config = _config()
    plain = small_config(map={"kind": "procedural", "size_cells": 128})
    regimes, base = _map(config), _map(plain)
    assert np.array_equal(_map(config).class_map, regimes.class_map)  # deterministic
    changed = regimes.class_map != base.class_map
    assert 0.3 < changed.mean() < 0.95  # open regions (a quarter of the map or so) unchanged
    # the first two random streams (the plain map's) are untouched by the regimes' own stream
    assert np.array_equal(regimes.class_map[~changed], base.class_map[~changed])


@pytest.mark.parametrize("kind, share", [(1, 1 - (6.5 / 8) ** 2), (2, (4 / 6) ** 2),
                                         (3, 1 - np.exp(-np.pi / 4.0 ** 2))])
def test_a_map_of_one_regime_is_that_regime_everywhere(kind, share):
    regime = KINDS[kind]
    terrain = _map(_config([regime]))
    names = list(terrain.class_names)
    painted = [regime[key] for key in ("ground", "street", "block", "post") if key in regime]
    assert set(np.unique(terrain.class_map)) == {names.index(n) for n in painted}
    # streets: two families of 1.5 m streets every 8 m; blocks: 4 m of every 6 m square;
    # posts: 1 m discs at one per 4 m square, placed at random (Poisson coverage)
    assert (terrain.class_map == names.index(painted[1])).mean() == pytest.approx(share, abs=0.03)


def test_rover_runs_on_a_regime_map():
    domain = NavigationDomain(_config(size=96), random_seed=3)
    result = domain.closed_loop("test", [0, 1], {}, n_slots=10, record_paths=False)
    assert {m for run in result["runs"] for m in run["results"]} == {"green_kelly", "random_order", "oracle"}


def test_an_unknown_terrain_in_a_regime_is_an_error_at_its_key():
    with pytest.raises(ValidationError, match=r"map.regimes.kinds.0.street: unknown terrain class 'tarmac'"):
        _config([{"kind": "streets", "street": "tarmac"}])


def test_maps_without_regimes_keep_their_evaluation_key():
    key = NavigationDomain(small_config(), random_seed=1).evaluation_key()
    assert "regimes" not in key["config"]["map"]
    assert "regimes" in NavigationDomain(_config(size=64), random_seed=1).evaluation_key()["config"]["map"]
