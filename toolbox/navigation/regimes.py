"""Terrain regimes: a procedural map cut into regions, each repainted in one regime.

With ``map.regimes`` set, the map is first generated as usual (vegetation, blobs, roads,
rectangles), then cut into Voronoi regions around sites jittered on a grid of
``region_size_m``; each region gets one regime of ``kinds`` (a shuffled round-robin, so every
kind covers about the same area), which repaints it:

* ``open``: the procedural terrain left as it is (open fields, scattered obstacles);
* ``streets``: a ground class (dense vegetation) crossed by a grid of narrow cheap streets;
* ``blocks``: lethal blocks on a grid, separated by corridors of one width;
* ``posts``: a ground class dotted with small lethal discs (a tree stand, a boulder field).

Every grid takes its own random orientation and offset. A map without ``regimes`` draws no
random number here, so its terrain is unchanged. The models live here (not in ``config``)
so that ``config`` stays short; it imports them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import Field
from scipy import ndimage

from toolbox.navigation.bounds import MAX_REGION_SITES_CELLS, Metres
from toolbox.scenario.schema import StrictModel


class OpenRegime(StrictModel):
    """The procedural terrain, left as generated."""

    kind: Literal["open"] = "open"


class StreetsRegime(StrictModel):
    """A grid of cheap streets through a ground class."""

    kind: Literal["streets"] = "streets"
    ground: str = Field("woods", description="Terrain class between the streets.")
    street: str = Field("road", description="Terrain class of the streets.")
    spacing_m: Metres = Field(12.0, description="Distance between neighbouring parallel streets, in metres.")
    width_m: Metres = Field(2.0, description="Width of each street, in metres.")


class BlocksRegime(StrictModel):
    """Lethal blocks on a grid, separated by corridors of one width."""

    kind: Literal["blocks"] = "blocks"
    ground: str = Field("grass", description="Terrain class of the corridors.")
    block: str = Field("building", description="Terrain class of the blocks.")
    block_m: Metres = Field(8.0, description="Side of each square block, in metres.")
    corridor_m: Metres = Field(3.0, description="Width of the corridors between blocks, in metres.")


class PostsRegime(StrictModel):
    """Small lethal discs scattered over a ground class."""

    kind: Literal["posts"] = "posts"
    ground: str = Field("brush", description="Terrain class between the posts.")
    post: str = Field("building", description="Terrain class of the posts.")
    radius_m: Metres = Field(0.75, description="Radius of each post, in metres.")
    spacing_m: Metres = Field(5.0, description="Mean distance between neighbouring posts (one per spacing² of area), in metres; at least half a cell (at most four posts per cell).")


Regime = Annotated[OpenRegime | StreetsRegime | BlocksRegime | PostsRegime,
                   Field(discriminator="kind")]


class RegimesConfig(StrictModel):
    """Regions of the map, each repainted in one regime (see :mod:`toolbox.navigation.regimes`)."""

    region_size_m: Metres = Field(40.0, description="Spacing of the grid on which the region sites are jittered, in metres; map cells x region sites at most 2.5e8 (each cell measures its distance to every site).")
    kinds: list[Regime] = Field(min_length=1, max_length=64, description="The regimes (at most 64), dealt to the regions in a shuffled round-robin.")


def regime_problem(regimes: RegimesConfig, size_cells: int, cell_size_m: float) -> str | None:
    """Why ``regimes`` cannot paint a map of ``size_cells`` cells of ``cell_size_m`` (None when
    they can), as ``KEY: message`` below ``regimes``."""
    n_side = max(1, int(np.ceil(size_cells / (regimes.region_size_m / cell_size_m))))
    work = size_cells ** 2 * n_side ** 2
    if work > MAX_REGION_SITES_CELLS:
        return (f"region_size_m: {size_cells}² cells x {n_side ** 2} region sites = {work:.3g} "
                f"distances; at most {MAX_REGION_SITES_CELLS:.3g}: use larger regions")
    for i, regime in enumerate(regimes.kinds):
        if isinstance(regime, PostsRegime) and regime.spacing_m < cell_size_m / 2:
            return (f"kinds.{i}.spacing_m: at least half a cell ({cell_size_m / 2:g} m); "
                    f"found {regime.spacing_m:g}")
    return None


def regime_terrains(regimes: RegimesConfig | None) -> list[tuple[str, str]]:
    """(field path, terrain class) of every class a regime paints, for name checks."""
    if regimes is None:
        return []
    return [(f"map.regimes.kinds.{i}.{key}", value)
            for i, regime in enumerate(regimes.kinds)
            for key, value in regime.model_dump().items() if key in ("ground", "street", "block", "post")]


def _grid_coordinates(rng: np.random.Generator, size: int, period: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Cell coordinates along two perpendicular axes at a random angle, modulo ``period``
    (cells), with a random offset."""
    angle = rng.uniform(0.0, np.pi / 2)
    rows, cols = np.mgrid[0:size, 0:size].astype(np.float64) + 0.5
    u = np.cos(angle) * cols + np.sin(angle) * rows + rng.uniform(0.0, period)
    v = -np.sin(angle) * cols + np.cos(angle) * rows + rng.uniform(0.0, period)
    return np.mod(u, period), np.mod(v, period)


def _paint(regime, rng: np.random.Generator, size: int, cell: float,
           index: dict[str, int], base: np.ndarray) -> np.ndarray:
    """The whole map painted in one regime (the caller keeps the regime's region)."""
    if isinstance(regime, OpenRegime):
        return base
    out = np.full((size, size), index[regime.ground], dtype=np.int16)
    if isinstance(regime, StreetsRegime):
        u, v = _grid_coordinates(rng, size, regime.spacing_m / cell)
        half = regime.width_m / cell / 2.0
        out[(u < 2 * half) | (v < 2 * half)] = index[regime.street]
    elif isinstance(regime, BlocksRegime):
        u, v = _grid_coordinates(rng, size, (regime.block_m + regime.corridor_m) / cell)
        side = regime.block_m / cell
        out[(u < side) & (v < side)] = index[regime.block]
    else:
        assert isinstance(regime, PostsRegime)
        count = rng.poisson(size * size * cell * cell / regime.spacing_m ** 2)
        centres = np.zeros((size, size), dtype=bool)
        centres[rng.integers(0, size, count), rng.integers(0, size, count)] = True
        out[ndimage.distance_transform_edt(~centres) <= regime.radius_m / cell] = index[regime.post]
    return out


def apply_regimes(class_map: np.ndarray, regimes: RegimesConfig, cell_size_m: float,
                  class_names: Sequence[str], rng: np.random.Generator) -> np.ndarray:
    """``class_map`` with every region repainted in its regime (a new array)."""
    size = class_map.shape[0]
    index = {name: i for i, name in enumerate(class_names)}
    spacing = regimes.region_size_m / cell_size_m
    n_side = max(1, int(np.ceil(size / spacing)))
    grid = (np.stack(np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="ij"), -1)
            .reshape(-1, 2) + rng.uniform(0.0, 1.0, (n_side * n_side, 2))) * spacing
    rows, cols = np.mgrid[0:size, 0:size] + 0.5
    distance = ((rows[..., None] - grid[:, 0]) ** 2 + (cols[..., None] - grid[:, 1]) ** 2)
    region = np.argmin(distance, axis=-1)
    n_kinds = len(regimes.kinds)
    deal = np.concatenate([rng.permutation(n_kinds) for _ in range(-(-len(grid) // n_kinds))])
    out = class_map.copy()
    for k, regime in enumerate(regimes.kinds):
        mask = np.isin(region, np.flatnonzero(deal[:len(grid)] == k))
        if mask.any():
            out[mask] = _paint(regime, rng, size, cell_size_m, index, class_map)[mask]
    return out
