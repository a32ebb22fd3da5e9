"""Map sources of the navigation domain (``domain.map``): procedural maps drawn from a seed,
or a real site's overhead and class-map or cost-map PNG files.

Map files must exist. As a scenario file loads (context ``check_files``) they must also be
PNGs of one size, 16 to 4096 pixels a side (read from the headers before any pixel is
decoded). Lengths are in metres; :mod:`toolbox.navigation.config` checks the ones that
matter against the cell size (how many cells a filter, a path or a region spans).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, ValidationInfo, model_validator

from toolbox.navigation.bounds import (MAX_MAP_CELLS, MAX_SIGMA_CELLS, CellSize, Metres)
from toolbox.navigation.regimes import RegimesConfig, regime_problem
from toolbox.scenario.schema import ExistingFile, StrictModel, check_files, png_size

Channel = Annotated[int, Field(ge=0, le=255)]
RGB = tuple[Channel, Channel, Channel]
"""An 8-bit colour; YAML lists are accepted (the field is lax only about list vs. tuple)."""


def rgb_field(default: tuple[int, int, int]) -> RGB:
    return Field(default, strict=False)  # type: ignore[return-value]


class VegetationConfig(StrictModel):
    """Vegetation regions: one smooth noise field cut at quantiles into classes."""

    classes: list[str] = Field(default_factory=lambda: ["grass", "brush", "woods"], min_length=1, max_length=256, description="Terrain classes of the vegetation regions, from the lowest noise values up.")
    fractions: list[Annotated[float, Field(ge=0.0, le=1e6)]] = Field(
        default_factory=lambda: [0.40, 0.25, 0.35], min_length=1, max_length=256
    )
    """Area fraction of each class (normalized to sum 1); low noise values get the first."""
    feature_size_m: Metres = 6.0
    """Correlation length of the noise field (standard deviation of its Gaussian), in metres;
    at most 256 cells (MAX_SIGMA_CELLS)."""

    @model_validator(mode="after")
    def _same_length(self) -> VegetationConfig:
        if len(self.classes) != len(self.fractions):
            raise ValueError(
                f"vegetation.classes has {len(self.classes)} entries but vegetation.fractions "
                f"has {len(self.fractions)}: give one fraction per class"
            )
        if sum(self.fractions) <= 0.0:
            raise ValueError("vegetation.fractions must not all be 0")
        return self


class RoadConfig(StrictModel):
    """Roads as smooth polylines between two map edges."""

    terrain: str = Field("road", description="Terrain class painted along the roads.")
    count: int = Field(5, ge=0, le=1000, description="Number of roads; at most 1000.")
    width_m: Metres = Field(2.0, description="Width of each road, in metres.")
    n_control_points: int = Field(5, ge=2, le=1000, description="Control points of each road's smooth polyline; at most 1000.")
    wiggle_fraction: float = Field(0.25, ge=0.0, le=1.0)
    """Sideways scatter of the control points, as a fraction of the map size."""


class BlobObstacles(StrictModel):
    """Blobs (ponds, rock fields): the top ``area_fraction`` of a smooth noise field."""

    kind: Literal["blobs"] = "blobs"
    terrain: str = Field("water", description="Terrain class of the blobs.")
    area_fraction: float = Field(0.10, ge=0.0, le=0.9, description="Fraction of the map area the blobs cover.")
    feature_size_m: Metres = Field(3.0, description="Correlation length of the blobs' noise field, in metres; at most 256 cells (MAX_SIGMA_CELLS).")


class RectangleObstacles(StrictModel):
    """Rotated rectangles (buildings) placed off the roads."""

    kind: Literal["rectangles"] = "rectangles"
    terrain: str = Field("building", description="Terrain class of the rectangles.")
    count: int = Field(25, ge=0, le=10_000, description="Rectangles to place; placement gives up after 20 x count attempts. At most 10000.")
    side_min_m: Metres = Field(3.0, description="Smallest side length of a rectangle, in metres.")
    side_max_m: Metres = Field(10.0, description="Largest side length of a rectangle, in metres.")

    @model_validator(mode="after")
    def _ordered(self) -> RectangleObstacles:
        if self.side_max_m < self.side_min_m:
            raise ValueError(f"side_max_m: must be >= side_min_m ({self.side_min_m:g}); found "
                             f"{self.side_max_m:g}")
        return self


Obstacles = Annotated[BlobObstacles | RectangleObstacles, Field(discriminator="kind")]


class ProceduralMap(StrictModel):
    """Maps generated from a seed: vegetation, then blobs, then roads, then rectangles."""

    kind: Literal["procedural"] = "procedural"
    size_cells: int = Field(256, ge=16, le=4096, description="Side of the square map, in cells; (n_train_maps + n_test_maps) x size_cells² at most 2^30 cells (MAX_MAP_CELLS).")
    cell_size_m: CellSize = Field(0.5, description="Side of one map cell, in metres; library paths are sampled at this step. At most 100 m.")
    vegetation: VegetationConfig = Field(default_factory=VegetationConfig, description="Vegetation regions, which cover the whole map first.")
    roads: RoadConfig = Field(default_factory=RoadConfig, description="Roads, painted over the vegetation and blobs.")
    obstacles: list[Obstacles] = Field(
        default_factory=lambda: [BlobObstacles(), RectangleObstacles()], max_length=64, description="Obstacles (at most 64): blobs are painted before the roads, rectangles after them and off the roads."
    )
    regimes: RegimesConfig | None = Field(None, description="Regions repainted in terrain regimes (streets, blocks, posts, open), after everything else; null = none.")
    n_train_maps: int = Field(8, ge=1, le=10_000)
    """Training maps (environments of split ``train`` come from runs on these)."""
    n_test_maps: int = Field(8, ge=1, le=10_000)
    """Held-out maps for split ``test`` and the closed loop."""

    @model_validator(mode="after")
    def _bounded_cells(self) -> ProceduralMap:
        """The maps' cells, and the scales their filters and regions span in cells."""
        cells = (self.n_train_maps + self.n_test_maps) * self.size_cells ** 2
        if cells > MAX_MAP_CELLS:
            raise ValueError(f"n_train_maps: (n_train_maps + n_test_maps) x size_cells² = "
                             f"{cells:.3g} cells; at most {MAX_MAP_CELLS:.3g} (2^30)")
        sigmas = [("vegetation.feature_size_m", self.vegetation.feature_size_m)] + [
            (f"obstacles.{i}.feature_size_m", o.feature_size_m)
            for i, o in enumerate(self.obstacles) if isinstance(o, BlobObstacles)]
        for key, metres in sigmas:
            if metres / self.cell_size_m > MAX_SIGMA_CELLS:
                raise ValueError(f"{key}: {metres:g} m is {metres / self.cell_size_m:.3g} cells of "
                                 f"{self.cell_size_m:g} m; at most {MAX_SIGMA_CELLS:g} cells (a "
                                 "Gaussian filter of that scale)")
        if self.regimes is not None:
            if (problem := regime_problem(self.regimes, self.size_cells, self.cell_size_m)):
                raise ValueError(f"regimes.{problem}")
        return self


MAP_SIDE_PIXELS = (16, 4096)
"""Smallest and largest side of a map image, as ``ProceduralMap.size_cells``."""


class _MapFiles(StrictModel):
    """Map files whose PNG headers are checked as a scenario file loads."""

    map_key: ClassVar[str]
    """The field of the map image beside ``overhead_png``."""

    @model_validator(mode="after")
    def _pngs_of_one_size(self, info: ValidationInfo) -> _MapFiles:
        if not check_files(info):
            return self
        low, high = MAP_SIDE_PIXELS
        sizes = {}
        for name in ("overhead_png", self.map_key):
            try:
                width, height = sizes[name] = png_size(getattr(self, name))
            except ValueError as error:
                raise ValueError(f"{name}: {error}") from None
            if not low <= min(width, height) <= max(width, height) <= high:
                raise ValueError(f"{name}: map of {width}x{height} pixels; each side must have {low} "
                                 f"to {high} pixels")
        if sizes[self.map_key] != sizes["overhead_png"]:
            raise ValueError(f"{self.map_key}: size %dx%d does not match overhead_png (%dx%d)"
                             % (*sizes[self.map_key], *sizes["overhead_png"]))
        return self


class LegendEntry(StrictModel):
    """A class-map colour and the terrain class it stands for."""

    colour_rgb: RGB = rgb_field((0, 0, 0))
    """Colour (8-bit RGB) of the class in the class-map PNG."""
    terrain: str = Field(description="Terrain class the colour stands for.")


class ClassMapFiles(_MapFiles):
    """A real site: overhead colour PNG plus a class-map PNG whose colours are in ``legend``."""

    kind: Literal["class_map_files"] = "class_map_files"
    map_key: ClassVar[str] = "class_map_png"
    overhead_png: ExistingFile = Field(description="Path of the overhead colour PNG the features are computed from.")
    class_map_png: ExistingFile = Field(description="Path of the class-map PNG (same size) whose colours are looked up in legend.")
    legend: list[LegendEntry] = Field(min_length=1, max_length=4096, description="Class-map colours and the terrain class of each; every colour of the map must be listed.")
    cell_size_m: CellSize = Field(0.5, description="Side of one pixel (map cell) on the ground, in metres; at most 100 m.")
    test_fraction: float = Field(0.5, gt=0.0, lt=1.0)
    """The rightmost ``test_fraction`` of the columns holds test starts and goals."""


class CostMapFiles(_MapFiles):
    """A real site: overhead colour PNG plus a grey cost-map PNG.

    A grey value ``v`` costs ``cost_per_m_at_0 + v / 255 * (cost_per_m_at_255 - cost_per_m_at_0)``
    per metre; values ``>= lethal_at_or_above`` are lethal.
    """

    kind: Literal["cost_map_files"] = "cost_map_files"
    map_key: ClassVar[str] = "cost_map_png"
    overhead_png: ExistingFile = Field(description="Path of the overhead colour PNG the features are computed from.")
    cost_map_png: ExistingFile = Field(description="Path of the grey cost-map PNG (same size) whose values give the cost per metre.")
    cost_per_m_at_0: float = Field(1.0, gt=0.0, le=1e6, description="Cost per metre of grey value 0; at most 1e6.")
    cost_per_m_at_255: float = Field(20.0, gt=0.0, le=1e6, description="Cost per metre of grey value 255 (linear in between); at most 1e6.")
    lethal_at_or_above: int = Field(255, ge=1, le=256, description="Grey values at or above this are lethal; 256 = none.")
    cell_size_m: CellSize = Field(0.5, description="Side of one pixel (map cell) on the ground, in metres; at most 100 m.")
    test_fraction: float = Field(0.5, gt=0.0, lt=1.0, description="The rightmost test_fraction of the columns holds test starts and goals.")


MapSource = Annotated[ProceduralMap | ClassMapFiles | CostMapFiles, Field(discriminator="kind")]


__all__ = ["BlobObstacles", "ClassMapFiles", "CostMapFiles", "LegendEntry", "MAP_SIDE_PIXELS",
           "MapSource", "ProceduralMap", "RectangleObstacles", "RoadConfig", "VegetationConfig"]
