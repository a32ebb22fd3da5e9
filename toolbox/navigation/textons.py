"""Textons (Winn et al. 2005): filter bank, shared k-means codebook, patch histograms.

The filter bank runs on the overhead colour image: at each scale a Gaussian on each of the
three colour channels, the x and y derivatives of a Gaussian and a Laplacian of Gaussian on
the luminance (6 responses per scale). The responses are standardized with statistics of the
fitting pixels, and a k-means codebook (scikit-learn) with ``n_textons`` centres is fitted
once on pixels of the training maps and shared by all maps. Each map's texton label map is
computed once; patch histograms are then cheap lookups:

* :class:`WorldPatchHistogram` – the paper's feature: histogram of the disc around the rover
  in the world frame (independent of the heading).
* :class:`SectorHistograms` – histograms of rover-frame sectors ahead / left / right for each
  range band, rotated with the heading.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage
from threadpoolctl import threadpool_limits

FILTERS_PER_SCALE = 6


def filter_bank(image_rgb: np.ndarray, scales_px: Sequence[float]) -> np.ndarray:
    """(H, W, 6 * len(scales)) float32 filter responses of an (H, W, 3) uint8 image."""
    image = np.asarray(image_rgb, dtype=np.float32) / 255.0
    luminance = image @ np.asarray([0.299, 0.587, 0.114], dtype=np.float32)
    responses = []
    for sigma in scales_px:
        for channel in range(3):
            responses.append(ndimage.gaussian_filter(image[..., channel], sigma, mode="reflect"))
        responses.append(ndimage.gaussian_filter(luminance, sigma, order=(0, 1), mode="reflect"))
        responses.append(ndimage.gaussian_filter(luminance, sigma, order=(1, 0), mode="reflect"))
        responses.append(ndimage.gaussian_laplace(luminance, sigma, mode="reflect"))
    return np.stack(responses, axis=-1)


class TextonModel:
    """k-means texton codebook over filter-bank responses (fit once, shared by all maps)."""

    def __init__(self, n_textons: int = 25, scales_px: Sequence[float] = (1.0, 2.0, 4.0),
                 n_fit_pixels: int = 20000, n_init: int = 2, random_state: int = 0) -> None:
        self.n_textons = n_textons
        self.scales_px = tuple(scales_px)
        self.n_fit_pixels = n_fit_pixels
        self.n_init = n_init
        self.random_state = random_state

    def fit(self, images: Sequence[np.ndarray], masks: Sequence[np.ndarray] | None = None
            ) -> TextonModel:
        """Fit on pixels sampled evenly from ``images`` (only where ``masks`` is True)."""
        from sklearn.cluster import KMeans

        rng = np.random.default_rng(self.random_state)
        per_image = max(self.n_fit_pixels // len(images), 1)
        samples = []
        for i, image in enumerate(images):
            responses = filter_bank(image, self.scales_px).reshape(-1, FILTERS_PER_SCALE * len(self.scales_px))
            allowed = (np.flatnonzero(np.asarray(masks[i]).ravel()) if masks is not None
                       else np.arange(responses.shape[0]))
            take = rng.choice(allowed, size=min(per_image, allowed.size), replace=False)
            samples.append(responses[take])
        data = np.concatenate(samples).astype(np.float64)
        self.mean_ = data.mean(axis=0)
        self.scale_ = np.where(data.std(axis=0) > 0, data.std(axis=0), 1.0)
        n_clusters = min(self.n_textons, data.shape[0])
        # one thread: the centres then do not depend on the machine's core count, so every
        # worker process that refits from the same scenario gets the same codebook
        with threadpool_limits(limits=1):
            self.kmeans_ = KMeans(n_clusters=n_clusters, n_init=self.n_init,
                                  random_state=self.random_state).fit((data - self.mean_) / self.scale_)
        self.centres_ = self.kmeans_.cluster_centers_
        return self

    def labels(self, image_rgb: np.ndarray) -> np.ndarray:
        """(H, W) int16 texton label of every pixel."""
        if not hasattr(self, "kmeans_"):
            raise RuntimeError("This TextonModel instance is not fitted yet. Call 'fit' first.")
        responses = filter_bank(image_rgb, self.scales_px)
        flat = (responses.reshape(-1, responses.shape[-1]) - self.mean_) / self.scale_
        with threadpool_limits(limits=1):
            labels = self.kmeans_.predict(flat.astype(self.centres_.dtype))
        return labels.reshape(responses.shape[:2]).astype(np.int16)


def _disc_offsets(radius_cells: float) -> tuple[np.ndarray, np.ndarray]:
    reach = int(np.ceil(radius_cells))
    dr, dc = np.mgrid[-reach:reach + 1, -reach:reach + 1]
    inside = dr**2 + dc**2 <= radius_cells**2
    return dr[inside].astype(np.intp), dc[inside].astype(np.intp)


class PaddedLabels:
    """A texton label map padded with the label ``n_textons`` ("outside the map")."""

    def __init__(self, labels: np.ndarray, n_textons: int, pad: int) -> None:
        self.n_textons = n_textons
        self.pad = pad
        self.padded = np.pad(labels, pad, constant_values=n_textons)

    def covers(self, row: int, col: int, reach: int) -> bool:
        """True when every cell within ``reach`` cells of (row, col) lies in the padded map."""
        height, width = self.padded.shape
        return (reach - self.pad <= row < height - self.pad - reach
                and reach - self.pad <= col < width - self.pad - reach)

    def lookup(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        r, c = rows + self.pad, cols + self.pad  # clamp in place (np.clip's wrapper is slow)
        np.minimum(np.maximum(r, 0, out=r), self.padded.shape[0] - 1, out=r)
        np.minimum(np.maximum(c, 0, out=c), self.padded.shape[1] - 1, out=c)
        return self.padded[r, c]


def _normalized(counts: np.ndarray, n_textons: int, total: np.ndarray | None = None) -> np.ndarray:
    """Drop the "outside" bin and normalize each row to sum 1 (uniform when empty); ``total``
    may give the rows' inside counts (``counts[..., :n_textons].sum(-1, keepdims=True)``)."""
    inside = counts[..., :n_textons]
    if total is None:
        total = inside.sum(axis=-1, keepdims=True)
    out = inside / np.maximum(total, 1)
    empty = total[..., 0] == 0
    if empty.any():
        out[empty] = 1.0 / n_textons
    return out


class WorldPatchHistogram:
    """Texton histogram of the world-frame disc of ``radius_m`` around a point."""

    def __init__(self, radius_m: float, cell_size_m: float, n_textons: int) -> None:
        self.n_textons = n_textons
        self.cell_size_m = cell_size_m
        self.dr, self.dc = _disc_offsets(radius_m / cell_size_m)
        self.pad = int(np.ceil(radius_m / cell_size_m)) + 1
        self.n_features = n_textons

    def __call__(self, labels: PaddedLabels, pose: np.ndarray) -> np.ndarray:
        row = int(np.floor(pose[1] / self.cell_size_m))
        col = int(np.floor(pose[0] / self.cell_size_m))
        counts = np.bincount(labels.lookup(row + self.dr, col + self.dc), minlength=self.n_textons + 1)
        return _normalized(counts, self.n_textons)


SECTORS = ("ahead", "left", "right")


class SectorHistograms:
    """Texton histograms of rover-frame sectors (ahead |phi| < 45 deg, left, right) per band."""

    def __init__(self, band_radii_m: Sequence[float], cell_size_m: float, n_textons: int) -> None:
        self.n_textons = n_textons
        self.cell_size_m = cell_size_m
        outer = float(band_radii_m[-1])
        reach = int(np.ceil(outer / cell_size_m))
        grid = (np.arange(-reach, reach + 1) + 0.0) * cell_size_m
        x, y = (g.ravel() for g in np.meshgrid(grid, grid, indexing="ij"))
        radius = np.hypot(x, y)
        phi = np.arctan2(y, x)
        sector = np.full(x.shape, -1)
        sector[np.abs(phi) < np.pi / 4] = 0
        sector[(phi >= np.pi / 4) & (phi < 3 * np.pi / 4)] = 1
        sector[(phi <= -np.pi / 4) & (phi > -3 * np.pi / 4)] = 2
        band = np.searchsorted(np.asarray(band_radii_m), radius, side="left")
        keep = (sector >= 0) & (band < len(band_radii_m)) & (radius > 0)
        self.x, self.y = x[keep], y[keep]
        self.group = (band[keep] * len(SECTORS) + sector[keep]).astype(np.intp)
        self.n_groups = len(band_radii_m) * len(SECTORS)
        self.pad = reach + 2
        self.n_features = self.n_groups * n_textons

    def __call__(self, labels: PaddedLabels, pose: np.ndarray) -> np.ndarray:
        c, s = np.cos(pose[2]), np.sin(pose[2])
        wx = pose[0] + c * self.x - s * self.y
        wy = pose[1] + s * self.x + c * self.y
        rows = np.floor(wy / self.cell_size_m).astype(np.intp)
        cols = np.floor(wx / self.cell_size_m).astype(np.intp)
        codes = self.group * (self.n_textons + 1) + labels.lookup(rows, cols)
        counts = np.bincount(codes, minlength=self.n_groups * (self.n_textons + 1))
        return _normalized(counts.reshape(self.n_groups, self.n_textons + 1), self.n_textons).ravel()


class PathHistograms:
    """Texton histograms of the cells under every library path from a pose.

    The same numbers as :func:`path_histograms` on the library's world points, with the
    rover-frame samples kept as two contiguous arrays and, when the label map's padding
    covers the paths' reach, one flat lookup without clamping. Also returns the paths' world
    end points (the per-path goal features need them).
    """

    def __init__(self, points_m: np.ndarray, cell_size_m: float, n_textons: int) -> None:
        """``points_m``: (P, S, 2) rover-frame samples (without the origin)."""
        self.x = np.ascontiguousarray(points_m[..., 0])
        self.y = np.ascontiguousarray(points_m[..., 1])
        self.cell_size_m = cell_size_m
        self.n_textons = n_textons
        self.reach_cells = int(np.ceil(np.abs(points_m).max() / cell_size_m)) + 1
        self._base = (np.arange(points_m.shape[0]) * (n_textons + 1))[:, None]

    def __call__(self, labels: PaddedLabels, pose: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P, n_textons) histograms, (P,) end x and (P,) end y in metres."""
        c, s = np.cos(pose[2]), np.sin(pose[2])
        wx = pose[0] + c * self.x - s * self.y
        wy = pose[1] + s * self.x + c * self.y
        rows = np.floor(wy / self.cell_size_m).astype(np.intp)
        cols = np.floor(wx / self.cell_size_m).astype(np.intp)
        row0 = int(np.floor(pose[1] / self.cell_size_m))
        col0 = int(np.floor(pose[0] / self.cell_size_m))
        if labels.covers(row0, col0, self.reach_cells):
            rows += labels.pad
            rows *= labels.padded.shape[1]
            rows += cols
            rows += labels.pad
            found = labels.padded.ravel()[rows]
        else:
            found = labels.lookup(rows, cols)
        codes = found + self._base
        counts = np.bincount(codes.ravel(), minlength=self._base.size * (self.n_textons + 1))
        counts = counts.reshape(-1, self.n_textons + 1)
        # every path has the same number of samples: the inside total is that minus "outside"
        total = self.x.shape[1] - counts[:, self.n_textons:]
        return _normalized(counts, self.n_textons, total), wx[:, -1], wy[:, -1]


def path_histograms(labels: PaddedLabels, points_m: np.ndarray, cell_size_m: float) -> np.ndarray:
    """(N, n_textons) texton histograms of the cells under N paths given as (N, S, 2) points."""
    rows = np.floor(points_m[..., 1] / cell_size_m).astype(np.intp)
    cols = np.floor(points_m[..., 0] / cell_size_m).astype(np.intp)
    n_paths = points_m.shape[0]
    width = labels.n_textons + 1
    codes = np.arange(n_paths)[:, None] * width + labels.lookup(rows, cols)
    counts = np.bincount(codes.ravel(), minlength=n_paths * width).reshape(n_paths, width)
    return _normalized(counts, labels.n_textons)
