"""Textons: filter bank shapes, shared codebook, label maps, histograms."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.navigation.terrain import generate_map
from toolbox.navigation.textons import (
    FILTERS_PER_SCALE,
    PaddedLabels,
    PathHistograms,
    SectorHistograms,
    TextonModel,
    WorldPatchHistogram,
    filter_bank,
    path_histograms,
)


@pytest.fixture(scope="module")
def images():
    from .helpers import small_config

    config = small_config()
    return [generate_map(config.map, config.terrain_classes,
                         np.random.SeedSequence(s)).overhead_rgb for s in (1, 2)]


@pytest.fixture(scope="module")
def model(images):
    return TextonModel(n_textons=25, n_fit_pixels=3000, n_init=1, random_state=3).fit(images)


def test_filter_bank_shapes():
    image = np.random.default_rng(0).integers(0, 256, (20, 30, 3)).astype(np.uint8)
    responses = filter_bank(image, (1.0, 2.0, 4.0))
    assert responses.shape == (20, 30, 3 * FILTERS_PER_SCALE)
    assert responses.dtype == np.float32 and np.isfinite(responses).all()
    flat = filter_bank(np.full((10, 10, 3), 77, np.uint8), (1.0,))
    np.testing.assert_allclose(flat[..., :3], 77 / 255, rtol=1e-5)  # Gaussians keep the colour
    np.testing.assert_allclose(flat[..., 3:], 0.0, atol=1e-4)  # derivatives vanish


def test_same_map_same_labels(model, images):
    labels = model.labels(images[0])
    assert labels.shape == images[0].shape[:2]
    assert labels.max() < 25 and len(np.unique(labels)) > 1
    np.testing.assert_array_equal(labels, model.labels(images[0]))
    again = TextonModel(n_textons=25, n_fit_pixels=3000, n_init=1, random_state=3).fit(images)
    np.testing.assert_array_equal(labels, again.labels(images[0]))
    assert len(np.unique(labels)) > 5


def test_unfitted_model_says_so(images):
    with pytest.raises(RuntimeError, match="not fitted yet"):
        TextonModel().labels(images[0])


def test_histograms_sum_to_one(model, images):
    labels = PaddedLabels(model.labels(images[0]), 25, pad=1)
    world = WorldPatchHistogram(5.0, 0.5, 25)
    sectors = SectorHistograms([3.0, 6.0], 0.5, 25)
    for pose in ([16.0, 16.0, 0.3], [0.2, 0.2, 2.0], [-50.0, 3.0, 0.0]):
        h = world(labels, np.array(pose))
        assert h.shape == (25,) and h.sum() == pytest.approx(1.0) and (h >= 0).all()
        s = sectors(labels, np.array(pose)).reshape(6, 25)
        np.testing.assert_allclose(s.sum(axis=1), 1.0)


def test_sector_histograms_turn_with_the_rover():
    labels = np.zeros((40, 40), dtype=np.int16)
    labels[:, 25:] = 1  # texton 1 east of x = 12.5 m
    padded = PaddedLabels(labels, 2, pad=1)
    sectors = SectorHistograms([5.0], 0.5, 2)
    facing_east = sectors(padded, np.array([10.25, 10.25, 0.0])).reshape(3, 2)
    facing_north = sectors(padded, np.array([10.25, 10.25, np.pi / 2])).reshape(3, 2)
    assert facing_east[0, 1] > 0.3  # ahead sees texton 1
    assert facing_north[2, 1] > 0.3 and facing_north[1, 1] == 0.0  # now on the right only
    np.testing.assert_allclose(sectors(padded, np.array([10.25, 10.25, 2 * np.pi])).reshape(3, 2),
                               facing_east)


@pytest.mark.parametrize("pose", [[20.3, 17.9, 0.4], [1.0, 1.0, -2.5], [39.6, 0.2, 1.2], [-3.0, 50.0, 0.0]],
                         ids=["inside", "near-corner", "edge", "off-map"])
def test_path_histograms_of_the_library_equal_the_generic_lookup(pose):
    """The fast per-path histograms (flat lookup, no clamping when the padding covers the
    paths) give exactly the generic ones, also near and beyond the map's edge."""
    from toolbox.navigation.config import LibraryConfig
    from toolbox.navigation.library import build_library

    rng = np.random.default_rng(0)
    labels = rng.integers(0, 6, size=(80, 80)).astype(np.int16)
    library = build_library(LibraryConfig(), 0.5)
    fast = PathHistograms(library.points_m[:, 1:], 0.5, 6)
    padded = PaddedLabels(labels, 6, pad=fast.reach_cells + 1)
    hist, end_x, end_y = fast(padded, np.array(pose))
    points = library.world_points(np.array(pose))
    np.testing.assert_array_equal(hist, path_histograms(PaddedLabels(labels, 6, pad=1), points[:, 1:], 0.5))
    np.testing.assert_array_equal(np.stack([end_x, end_y], axis=1), points[:, -1])
