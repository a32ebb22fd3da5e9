"""Scenario section of the navigation domain: terrain, map source, rover, library, features.

Every model derives from :class:`toolbox.schema.StrictModel` (closed, strict, frozen). Units
are in the field names; variants are chosen by a ``kind:`` field. The defaults are the
cluttered paper-size terrain tuned with ``benchmarks/rover.py``: vegetation drawn 40/25/35%
grass/brush/woods, then 10% water, five 2 m roads and 25 buildings painted over it (test map 0
ends up 14% road, 29% grass, 17% brush, 26% woods, 8% water, 5% buildings), costs 1/3/10/30
per metre; there the oracle was 34% cheaper than Green–Kelly at N = 30 over 580 runs.

Map files must exist. As a scenario file loads (context ``check_files``) they must also be
PNGs of one size, 16 to 4096 pixels a side (read from the headers before any pixel is
decoded), and :mod:`toolbox.navigation.terrain` then decodes them as the domain will, so a
colour missing from the legend or an all-lethal map is an error at its key.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, ValidationInfo, model_validator

from toolbox.navigation.regimes import RegimesConfig, regime_terrains
from toolbox.schema import ExistingFile, StrictModel, check_files, png_size

Channel = Annotated[int, Field(ge=0, le=255)]
RGB = tuple[Channel, Channel, Channel]
"""An 8-bit colour; YAML lists are accepted (the field is lax only about list vs. tuple)."""


def _rgb(default: tuple[int, int, int]) -> RGB:
    return Field(default, strict=False)  # type: ignore[return-value]


class TerrainClass(StrictModel):
    """One terrain class: how it looks from above and what it costs to cross."""

    name: str = Field(min_length=1, description="Name of the class, used by map sources and legends; names must be unique.")
    colour_rgb: RGB = _rgb((128, 128, 128))
    """Base colour (8-bit RGB) of the class in procedural overhead images."""
    texture: Literal["noise", "stripes", "speckle"] = Field("noise", description="Pattern added to the base colour in procedural overhead images.")
    texture_amplitude: float = Field(25.0, ge=0.0, le=255.0)
    """Peak deviation of the texture from ``colour_rgb``, in 8-bit units."""
    texture_period_m: float = Field(2.0, gt=0.0)
    """Correlation length (noise), stripe period (stripes) or dot spacing (speckle)."""
    cost_per_m: float = Field(1.0, gt=0.0)
    """Mobility cost per metre travelled; ignored when ``lethal``."""
    lethal: bool = Field(False, description="The rover cannot cross this class: its cells cost infinity.")


def default_terrain_classes() -> list[TerrainClass]:
    return [
        TerrainClass(name="road", colour_rgb=(150, 140, 120), texture="stripes",
                     texture_amplitude=12.0, texture_period_m=1.5, cost_per_m=1.0),
        TerrainClass(name="grass", colour_rgb=(110, 160, 70), texture="noise",
                     texture_amplitude=18.0, texture_period_m=1.0, cost_per_m=3.0),
        TerrainClass(name="brush", colour_rgb=(130, 120, 60), texture="speckle",
                     texture_amplitude=40.0, texture_period_m=1.5, cost_per_m=10.0),
        TerrainClass(name="woods", colour_rgb=(40, 80, 35), texture="noise",
                     texture_amplitude=30.0, texture_period_m=3.0, cost_per_m=30.0),
        TerrainClass(name="water", colour_rgb=(50, 80, 150), texture="stripes",
                     texture_amplitude=15.0, texture_period_m=4.0, lethal=True),
        TerrainClass(name="building", colour_rgb=(190, 185, 180), texture="speckle",
                     texture_amplitude=20.0, texture_period_m=1.0, lethal=True),
    ]


# --------------------------------------------------------------------------------------
# Map sources


class VegetationConfig(StrictModel):
    """Vegetation regions: one smooth noise field cut at quantiles into classes."""

    classes: list[str] = Field(default_factory=lambda: ["grass", "brush", "woods"], min_length=1, description="Terrain classes of the vegetation regions, from the lowest noise values up.")
    fractions: list[Annotated[float, Field(ge=0.0)]] = Field(
        default_factory=lambda: [0.40, 0.25, 0.35], min_length=1
    )
    """Area fraction of each class (normalized to sum 1); low noise values get the first."""
    feature_size_m: float = Field(6.0, gt=0.0)
    """Correlation length of the noise field (standard deviation of its Gaussian)."""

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
    count: int = Field(5, ge=0, description="Number of roads.")
    width_m: float = Field(2.0, gt=0.0, description="Width of each road, in metres.")
    n_control_points: int = Field(5, ge=2, description="Control points of each road's smooth polyline.")
    wiggle_fraction: float = Field(0.25, ge=0.0, le=1.0)
    """Sideways scatter of the control points, as a fraction of the map size."""


class BlobObstacles(StrictModel):
    """Blobs (ponds, rock fields): the top ``area_fraction`` of a smooth noise field."""

    kind: Literal["blobs"] = "blobs"
    terrain: str = Field("water", description="Terrain class of the blobs.")
    area_fraction: float = Field(0.10, ge=0.0, le=0.9, description="Fraction of the map area the blobs cover.")
    feature_size_m: float = Field(3.0, gt=0.0, description="Correlation length of the blobs' noise field, in metres.")


class RectangleObstacles(StrictModel):
    """Rotated rectangles (buildings) placed off the roads."""

    kind: Literal["rectangles"] = "rectangles"
    terrain: str = Field("building", description="Terrain class of the rectangles.")
    count: int = Field(25, ge=0, description="Rectangles to place; placement gives up after 20 x count attempts.")
    side_min_m: float = Field(3.0, gt=0.0, description="Smallest side length of a rectangle, in metres.")
    side_max_m: float = Field(10.0, gt=0.0, description="Largest side length of a rectangle, in metres.")

    @model_validator(mode="after")
    def _ordered(self) -> RectangleObstacles:
        if self.side_max_m < self.side_min_m:
            raise ValueError("side_max_m must be >= side_min_m")
        return self


Obstacles = Annotated[BlobObstacles | RectangleObstacles, Field(discriminator="kind")]


class ProceduralMap(StrictModel):
    """Maps generated from a seed: vegetation, then blobs, then roads, then rectangles."""

    kind: Literal["procedural"] = "procedural"
    size_cells: int = Field(256, ge=16, le=4096, description="Side of the square map, in cells.")
    cell_size_m: float = Field(0.5, gt=0.0, description="Side of one map cell, in metres; library paths are sampled at this step.")
    vegetation: VegetationConfig = Field(default_factory=VegetationConfig, description="Vegetation regions, which cover the whole map first.")
    roads: RoadConfig = Field(default_factory=RoadConfig, description="Roads, painted over the vegetation and blobs.")
    obstacles: list[Obstacles] = Field(
        default_factory=lambda: [BlobObstacles(), RectangleObstacles()], description="Obstacles: blobs are painted before the roads, rectangles after them and off the roads."
    )
    regimes: RegimesConfig | None = Field(None, description="Regions repainted in terrain regimes (streets, blocks, posts, open), after everything else; null = none.")
    n_train_maps: int = Field(8, ge=1)
    """Training maps (environments of split ``train`` come from runs on these)."""
    n_test_maps: int = Field(8, ge=1)
    """Held-out maps for split ``test`` and the closed loop."""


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

    colour_rgb: RGB = _rgb((0, 0, 0))
    """Colour (8-bit RGB) of the class in the class-map PNG."""
    terrain: str = Field(description="Terrain class the colour stands for.")


class ClassMapFiles(_MapFiles):
    """A real site: overhead colour PNG plus a class-map PNG whose colours are in ``legend``."""

    kind: Literal["class_map_files"] = "class_map_files"
    map_key: ClassVar[str] = "class_map_png"
    overhead_png: ExistingFile = Field(description="Path of the overhead colour PNG the features are computed from.")
    class_map_png: ExistingFile = Field(description="Path of the class-map PNG (same size) whose colours are looked up in legend.")
    legend: list[LegendEntry] = Field(min_length=1, description="Class-map colours and the terrain class of each; every colour of the map must be listed.")
    cell_size_m: float = Field(0.5, gt=0.0, description="Side of one pixel (map cell) on the ground, in metres.")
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
    cost_per_m_at_0: float = Field(1.0, gt=0.0, description="Cost per metre of grey value 0.")
    cost_per_m_at_255: float = Field(20.0, gt=0.0, description="Cost per metre of grey value 255 (linear in between).")
    lethal_at_or_above: int = Field(255, ge=1, le=256, description="Grey values at or above this are lethal; 256 = none.")
    cell_size_m: float = Field(0.5, gt=0.0, description="Side of one pixel (map cell) on the ground, in metres.")
    test_fraction: float = Field(0.5, gt=0.0, lt=1.0, description="The rightmost test_fraction of the columns holds test starts and goals.")


MapSource = Annotated[ProceduralMap | ClassMapFiles | CostMapFiles, Field(discriminator="kind")]


# --------------------------------------------------------------------------------------
# Rover, library, features, training states, penalties


class RoverConfig(StrictModel):
    min_start_goal_distance_m: float = Field(40.0, ge=0.0, description="Smallest straight-line distance from a start to its goal, in metres.")
    max_start_goal_distance_m: float = Field(80.0, gt=0.0, description="Largest straight-line distance from a start to its goal, in metres.")
    goal_radius_m: float = Field(2.0, gt=0.0, description="A run reaches the goal once the rover is within this distance of it, in metres.")
    max_steps: int = Field(150, ge=1, description="Most planning steps of one run; a run not at the goal by then fails.")
    execute_fraction: float = Field(0.25, gt=0.0, le=1.0)
    """Fraction of the chosen path's length driven before replanning."""
    heading_penalty_m: float = Field(8.0, ge=0.0)
    """Heading term of a path's cost: ending at angle d from the direction in which the
    cost-to-go falls fastest costs ``heading_penalty_m * cost_per_m(end) * (1 - cos d) / 2``
    more (the 8-connected cost-to-go is that of a point that turns on the spot). The default
    is about a U-turn at the library's tightest radius (pi / 0.4 per m = 7.9 m). 0 = off."""
    margin_m: float = Field(5.0, ge=0.0)
    """Starts and goals keep this distance from the map border."""
    start_min_free_paths_fraction: float = Field(0.1, ge=0.0, le=1.0)
    """A start pose is accepted only if at least this fraction of the library paths from it
    is free of lethal cells (at least one path always), so runs start in the open."""

    @model_validator(mode="after")
    def _ordered(self) -> RoverConfig:
        if self.max_start_goal_distance_m < self.min_start_goal_distance_m:
            raise ValueError("max_start_goal_distance_m must be >= min_start_goal_distance_m")
        return self


class LibraryConfig(StrictModel):
    """Mother set: curvature ramps kappa(s) = k0 + (k1 - k0) s / L on a levels x levels grid.

    The diagonal k0 = k1 are the constant-curvature arcs; the rest vary linearly (clothoid
    segments). ``n_curvature_levels ** 2`` paths, at least 529 (>= 500).
    """

    length_m: float = Field(10.0, gt=0.0, description="Arc length of every library path, in metres (rounded to whole map cells).")
    max_curvature_per_m: float = Field(0.4, gt=0.0, description="Largest absolute start and end curvature of a path, in 1/m.")
    n_curvature_levels: int = Field(31, ge=23, le=101, description="Levels, evenly from -max to +max, that k0 and k1 each take.")

    @property
    def n_paths(self) -> int:
        return self.n_curvature_levels**2


class TextonConfig(StrictModel):
    n_textons: int = Field(25, ge=2, le=256, description="Textons (k-means clusters) of the shared codebook: the length of each histogram.")
    filter_scales_px: list[Annotated[float, Field(gt=0.0)]] = Field(
        default_factory=lambda: [1.0, 2.0, 4.0], min_length=1, description="Gaussian scales (sigma, in pixels) of the filter bank; 6 responses per scale."
    )
    n_fit_pixels: int = Field(20000, ge=100)
    """Pixels sampled from the training maps to fit k-means (once, shared by all maps)."""
    kmeans_n_init: int = Field(2, ge=1, description="k-means restarts when the codebook is fitted (scikit-learn's n_init).")


class PaperFeatures(StrictModel):
    """The paper's features: world-frame texton histogram of the patch around the rover."""

    kind: Literal["paper"] = "paper"
    patch_radius_m: float = Field(10.0, gt=0.0, description="Radius of the patch around the rover whose texton histogram is the feature vector, in metres.")
    per_action: bool = False
    """Also give per-path features F (see :class:`RoverFrameFeatures`)."""


class RoverFrameFeatures(StrictModel):
    """Texton histograms in rover-frame sectors (ahead, left, right; per range band), plus the
    goal's bearing (cos, sin) and distance relative to the heading."""

    kind: Literal["rover_frame"] = "rover_frame"
    range_bands_m: list[Annotated[float, Field(gt=0.0)]] = Field(
        default_factory=lambda: [10.0], min_length=1
    )
    """Outer radii of the range bands, increasing."""
    goal_distance_scale_m: float = Field(50.0, gt=0.0, description="The goal distance feature is the distance over this, capped at 4, in metres.")
    per_action: bool = False
    """Also give per-path features F (n_paths x (n_textons + 2)): the texton histogram of the
    cells under each path, its progress towards the goal (distance gained / length) and the
    cosine between its end heading and the goal's direction from its end. Appearance and
    geometry only, never the cost map. F is n_paths times larger than X: opt in."""

    @model_validator(mode="after")
    def _increasing(self) -> RoverFrameFeatures:
        if any(b <= a for a, b in zip(self.range_bands_m, self.range_bands_m[1:])):
            raise ValueError("range_bands_m must increase")
        return self


FeatureConfig = Annotated[PaperFeatures | RoverFrameFeatures, Field(discriminator="kind")]


class TrainingStatesConfig(StrictModel):
    """Rover states for learning: runs on the maps of a split, visited by these policies."""

    visit_policies: list[Literal["oracle", "green_kelly", "random"]] = Field(
        default_factory=lambda: ["oracle", "green_kelly", "random"], min_length=1, description="Policies whose runs visit the training states, taken in turn, one per run."
    )
    visit_n_paths: int = Field(30, ge=1)
    """Budget N of the visiting Green–Kelly and random policies."""
    states_per_run: int = Field(8, ge=1)
    """Environment index i is state i % states_per_run of run i // states_per_run."""


class FailurePenaltyConfig(StrictModel):
    """How failures are charged, so no cost is infinite and no run is dropped.

    * A lethal library path (crosses a lethal cell, leaves the map or ends where the goal
      cannot be reached) costs ``path_factor * max(worst finite path cost from the state,
      cost-to-go from the state + length * highest mobility cost)``.
    * A run that does not reach the goal costs what it drove plus
      ``run_cost_to_go_factor * cost-to-go`` from where it stopped (its own charge). In the
      closed loop of a study every failure of a start/goal pair is then charged the highest
      charge of any method on that pair, so it never costs less than a finished run.
    """

    path_factor: float = Field(1.5, ge=1.0, description="Factor on max(worst finite path cost, cost-to-go + length x highest mobility cost), charged for a lethal path.")
    run_cost_to_go_factor: float = Field(2.0, ge=1.0, description="Factor on the cost-to-go from where a failed run stopped, added to what it drove.")


class NavigationConfig(StrictModel):
    """The navigation domain section of a scenario."""

    kind: Literal["navigation"] = "navigation"
    terrain_classes: list[TerrainClass] = Field(
        default_factory=default_terrain_classes, min_length=1, description="Terrain classes: the look and the cost per metre of each."
    )
    map: MapSource = Field(default_factory=ProceduralMap, description="Where the maps come from, chosen by kind: procedural, class-map files or cost-map files.")
    rover: RoverConfig = Field(default_factory=RoverConfig, description="Starts, goals and the receding-horizon runs of the rover.")
    library: LibraryConfig = Field(default_factory=LibraryConfig, description="The mother set of curvature-ramp paths (the actions).")
    textons: TextonConfig = Field(default_factory=TextonConfig, description="The texton codebook behind the features.")
    features: FeatureConfig = Field(default_factory=RoverFrameFeatures, description="Context features, chosen by kind (paper or rover_frame).")
    training_states: TrainingStatesConfig = Field(default_factory=TrainingStatesConfig, description="How the rover states for learning are collected.")
    failure_penalty: FailurePenaltyConfig = Field(default_factory=FailurePenaltyConfig, description="How failed paths and runs are charged.")

    @model_validator(mode="after")
    def _names_resolve(self) -> NavigationConfig:
        names = [c.name for c in self.terrain_classes]
        if len(set(names)) != len(names):
            raise ValueError(f"terrain_classes names must be unique, got {names}")
        if not any(not c.lethal for c in self.terrain_classes):
            raise ValueError("at least one terrain class must be non-lethal")
        used: list[tuple[str, str]] = []
        if isinstance(self.map, ProceduralMap):
            used += [("map.vegetation.classes", n) for n in self.map.vegetation.classes]
            if self.map.roads.count > 0:
                used.append(("map.roads.terrain", self.map.roads.terrain))
            used += [(f"map.obstacles.{i}.terrain", o.terrain)
                     for i, o in enumerate(self.map.obstacles)] + regime_terrains(self.map.regimes)
        elif isinstance(self.map, ClassMapFiles):
            used += [(f"map.legend.{i}.terrain", e.terrain) for i, e in enumerate(self.map.legend)]
        for where, name in used:
            if name not in names:
                raise ValueError(f"{where}: unknown terrain class {name!r}; choose from {names}")
        return self

    @model_validator(mode="after")
    def _map_files_decode(self, info: ValidationInfo) -> NavigationConfig:
        """Decode the map files as the domain will (as a scenario file loads)."""
        source = self.map
        if isinstance(source, ProceduralMap) or not check_files(info):
            return self
        from toolbox.navigation import terrain  # it imports this module

        second = source.map_key
        try:
            if isinstance(source, ClassMapFiles):
                terrain.load_class_map_files(source, self.terrain_classes)
            else:
                terrain.load_cost_map_files(source)
        except terrain.MapFileError as error:  # its message starts with the file's path
            text = str(error)
            for key in (second, "overhead_png"):
                if text.startswith(prefix := f"{getattr(source, key)}: "):
                    raise ValueError(f"map.{key}: {text[len(prefix):]}") from None
            raise ValueError(f"map.{second}: {text}") from None
        return self
