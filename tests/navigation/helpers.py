"""Small navigation scenarios for fast tests (64 x 64 cells at 0.5 m, 529-path library)."""

from __future__ import annotations

import numpy as np
from PIL import Image

from toolbox.navigation.config import NavigationConfig


def small_config(**overrides) -> NavigationConfig:
    data = {
        "kind": "navigation",
        "map": {"kind": "procedural", "size_cells": 64, "cell_size_m": 0.5,
                "vegetation": {"feature_size_m": 2.0}, "roads": {"count": 1, "width_m": 2.0},
                "obstacles": [{"kind": "blobs", "terrain": "water", "area_fraction": 0.05,
                               "feature_size_m": 2.0},
                              {"kind": "rectangles", "terrain": "building", "count": 3,
                               "side_min_m": 1.5, "side_max_m": 3.0}],
                "n_train_maps": 2, "n_test_maps": 2},
        "rover": {"min_start_goal_distance_m": 8.0, "max_start_goal_distance_m": 20.0,
                  "margin_m": 3.0, "max_steps": 150},
        "library": {"length_m": 5.0, "n_curvature_levels": 23, "max_curvature_per_m": 0.5},
        "textons": {"n_fit_pixels": 3000, "kmeans_n_init": 1},
        "training_states": {"states_per_run": 4},
    }
    for key, value in overrides.items():
        data[key] = _merged(data.get(key), value)
    return NavigationConfig.model_validate(data)


def _merged(base, override):
    """Shallow merge of a section; a section of another ``kind`` replaces the default."""
    if isinstance(base, dict) and isinstance(override, dict) and (
            override.get("kind", base.get("kind")) == base.get("kind")):
        return {**base, **override}
    return override


def write_png(path, array: np.ndarray) -> str:
    Image.fromarray(np.asarray(array, dtype=np.uint8)).save(path)
    return str(path)
