"""Procedural maps, loading from PNG files and clear errors for bad map files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from .helpers import small_config, write_png
from toolbox.navigation.config import ClassMapFiles, CostMapFiles, NavigationConfig
from toolbox.navigation.map_files import MapFileError, load_class_map_files, load_cost_map_files
from toolbox.navigation.terrain import generate_map


def _map(config, entropy):
    return generate_map(config.map, config.terrain_classes, np.random.SeedSequence(entropy))


def test_procedural_map_is_deterministic_per_seed(config):
    a, b, c = _map(config, 7), _map(config, 7), _map(config, 8)
    np.testing.assert_array_equal(a.class_map, b.class_map)
    np.testing.assert_array_equal(a.overhead_rgb, b.overhead_rgb)
    np.testing.assert_array_equal(a.cost_per_m, b.cost_per_m)
    assert not np.array_equal(a.class_map, c.class_map)
    assert a.overhead_rgb.shape == (64, 64, 3) and a.overhead_rgb.dtype == np.uint8


def test_procedural_map_classes_costs_and_fractions():
    config = small_config(map={"kind": "procedural", "size_cells": 64,
                               "vegetation": {"classes": ["grass", "woods"], "fractions": [0.7, 0.3]},
                               "roads": {"count": 0}, "obstacles": []})
    terrain = _map(config, 1)
    names = list(terrain.class_names)
    woods = terrain.class_map == names.index("woods")
    assert woods.mean() == pytest.approx(0.3, abs=1e-3)
    assert set(np.unique(terrain.class_map)) == {names.index("grass"), names.index("woods")}
    by_name = {c.name: c for c in config.terrain_classes}
    assert np.all(terrain.cost_per_m[woods] == by_name["woods"].cost_per_m)
    assert not terrain.lethal.any()


def test_obstacles_are_lethal_and_roads_drawn(config):
    terrain = _map(config, 3)
    names = list(terrain.class_names)
    for lethal_name in ("water", "building"):
        cells = terrain.class_map == names.index(lethal_name)
        assert cells.any()
        assert np.isinf(terrain.cost_per_m[cells]).all()
    assert (terrain.class_map == names.index("road")).any()


def _legend():
    return [{"colour_rgb": [0, 255, 0], "terrain": "grass"},
            {"colour_rgb": [0, 0, 255], "terrain": "water"}]


def test_load_class_map_png_pair(tmp_path):
    overhead = np.zeros((12, 16, 3), dtype=np.uint8)
    overhead[..., 1] = 120
    coded = np.zeros((12, 16, 3), dtype=np.uint8)
    coded[..., 1] = 255
    coded[4:7, 5:9] = (0, 0, 255)
    source = ClassMapFiles.model_validate(
        {"kind": "class_map_files", "overhead_png": write_png(tmp_path / "o.png", overhead),
         "class_map_png": write_png(tmp_path / "c.png", coded), "legend": _legend(),
         "cell_size_m": 0.25})
    classes = NavigationConfig().terrain_classes
    terrain = load_class_map_files(source, classes)
    assert terrain.shape == (12, 16) and terrain.cell_size_m == 0.25
    assert np.isinf(terrain.cost_per_m[4:7, 5:9]).all()
    assert terrain.lethal.sum() == 12
    grass = next(c for c in classes if c.name == "grass")
    assert terrain.cost_per_m[0, 0] == grass.cost_per_m
    np.testing.assert_array_equal(terrain.overhead_rgb, overhead)


def test_load_cost_map_png(tmp_path):
    grey = np.full((10, 10), 0, dtype=np.uint8)
    grey[:, 5] = 255
    grey[0, 0] = 51
    source = CostMapFiles(overhead_png=write_png(tmp_path / "o.png", np.zeros((10, 10, 3))),
                          cost_map_png=write_png(tmp_path / "cost.png", grey),
                          cost_per_m_at_0=1.0, cost_per_m_at_255=11.0, lethal_at_or_above=255)
    terrain = load_cost_map_files(source)
    assert np.isinf(terrain.cost_per_m[:, 5]).all()
    assert terrain.cost_per_m[0, 0] == pytest.approx(3.0)
    assert terrain.cost_per_m[1, 1] == pytest.approx(1.0)


@pytest.mark.parametrize("case", ["missing", "not_an_image", "size_mismatch", "unknown_colour"])
def test_bad_map_file_error_names_the_file(tmp_path, case):
    overhead = write_png(tmp_path / "overhead.png", np.zeros((8, 8, 3)))
    coded = np.zeros((8, 8, 3), dtype=np.uint8)
    coded[..., 1] = 255
    class_png = write_png(tmp_path / "classes.png", coded)
    if case == "not_an_image":
        (tmp_path / "classes.png").write_bytes(b"this is not a png")
    elif case == "size_mismatch":
        class_png = write_png(tmp_path / "classes.png", np.zeros((9, 8, 3)))
    elif case == "unknown_colour":
        coded[2, 3] = (1, 2, 3)
        class_png = write_png(tmp_path / "classes.png", coded)
    source = ClassMapFiles.model_validate(
        {"overhead_png": overhead, "class_map_png": class_png, "legend": _legend()})
    if case == "missing":  # gone after the scenario was loaded
        Path(class_png).unlink()
    with pytest.raises(MapFileError, match=re.escape(class_png)) as error:
        load_class_map_files(source, NavigationConfig().terrain_classes)
    if case == "unknown_colour":
        assert "(1, 2, 3) at column 3, row 2" in str(error.value)


def test_scenario_rejects_a_map_file_that_does_not_exist(tmp_path):
    overhead = write_png(tmp_path / "overhead.png", np.zeros((8, 8, 3)))
    with pytest.raises(ValidationError, match=re.escape(f"file not found: {tmp_path / 'nowhere.png'}")):
        ClassMapFiles.model_validate({"overhead_png": overhead, "class_map_png": str(tmp_path / "nowhere.png"),
                                      "legend": _legend()})


@pytest.mark.parametrize(
    ("data", "message"),
    [({"map": {"kind": "procedural", "roads": {"terrain": "highway"}}}, "map.roads.terrain"),
     ({"map": {"kind": "procedural", "size_cell": 64}}, "size_cell"),
     ({"library": {"n_curvature_levels": 10}}, "greater than or equal to 23"),
     ({"features": {"kind": "world"}}, "features"),
     ({"rover": {"goal_radius_m": "2"}}, "goal_radius_m")],
    ids=["unknown-terrain", "typo", "small-library", "bad-kind", "wrong-type"])
def test_config_errors_name_the_field(data, message):
    with pytest.raises(ValidationError, match=re.escape(message)):
        NavigationConfig.model_validate({"kind": "navigation", **data})


def test_default_config_round_trips_through_json():
    config = NavigationConfig()
    again = NavigationConfig.model_validate_json(config.model_dump_json())
    assert again == config
    assert config.library.n_paths >= 500
