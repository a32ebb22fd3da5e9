"""Scenario section of the navigation domain: terrain, map source, rover, library, features.

Every model derives from :class:`toolbox.scenario.schema.StrictModel` (closed, strict, frozen). Units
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

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, model_validator

from toolbox.navigation.bounds import (MAX_SIGMA_CELLS, MAX_SPAN_CELLS, Distance, Metres)
from toolbox.navigation.map_config import (MAP_SIDE_PIXELS, RGB, BlobObstacles, ClassMapFiles,
                                           CostMapFiles, LegendEntry, MapSource, ProceduralMap,
                                           RectangleObstacles, RoadConfig, VegetationConfig, rgb_field)
from toolbox.navigation.regimes import regime_terrains
from toolbox.scenario.schema import StrictModel, check_files
from toolbox.workload import Workload

class TerrainClass(StrictModel):
    """One terrain class: how it looks from above and what it costs to cross."""

    name: str = Field(min_length=1, description="Name of the class, used by map sources and legends; names must be unique.")
    colour_rgb: RGB = rgb_field((128, 128, 128))
    """Base colour (8-bit RGB) of the class in procedural overhead images."""
    texture: Literal["noise", "stripes", "speckle"] = Field("noise", description="Pattern added to the base colour in procedural overhead images.")
    texture_amplitude: float = Field(25.0, ge=0.0, le=255.0)
    """Peak deviation of the texture from ``colour_rgb``, in 8-bit units."""
    texture_period_m: Metres = 2.0
    """Correlation length (noise), stripe period (stripes) or dot spacing (speckle), in metres;
    at most 512 cells of a procedural map (its noise filter's scale is half of it)."""
    cost_per_m: float = Field(1.0, gt=0.0, le=1e6)
    """Mobility cost per metre travelled; ignored when ``lethal``. At most 1e6."""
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
# Rover, library, features, training states, penalties


class RoverConfig(StrictModel):
    min_start_goal_distance_m: Distance = Field(40.0, description="Smallest straight-line distance from a start to its goal, in metres; below the diagonal of the map inside margin_m.")
    max_start_goal_distance_m: Metres = Field(80.0, description="Largest straight-line distance from a start to its goal, in metres.")
    goal_radius_m: Metres = Field(2.0, description="A run reaches the goal once the rover is within this distance of it, in metres.")
    max_steps: int = Field(150, ge=1, le=10_000, description="Most planning steps of one run; a run not at the goal by then fails. At most 10000 (test runs x budgets x max_steps at most 1e7).")
    execute_fraction: float = Field(0.25, gt=0.0, le=1.0)
    """Fraction of the chosen path's length driven before replanning."""
    heading_penalty_m: Distance = 8.0
    """Heading term of a path's cost: ending at angle d from the direction in which the
    cost-to-go falls fastest costs ``heading_penalty_m * cost_per_m(end) * (1 - cos d) / 2``
    more (the 8-connected cost-to-go is that of a point that turns on the spot). The default
    is about a U-turn at the library's tightest radius (pi / 0.4 per m = 7.9 m). 0 = off."""
    margin_m: Distance = 5.0
    """Starts and goals keep this distance from the map border (less than half the map side)."""
    start_min_free_paths_fraction: float = Field(0.1, ge=0.0, le=1.0)
    """A start pose is accepted only if at least this fraction of the library paths from it
    is free of lethal cells (at least one path always), so runs start in the open."""

    @model_validator(mode="after")
    def _ordered(self) -> RoverConfig:
        if self.max_start_goal_distance_m < self.min_start_goal_distance_m:
            raise ValueError(f"max_start_goal_distance_m: must be >= min_start_goal_distance_m "
                             f"({self.min_start_goal_distance_m:g}); found "
                             f"{self.max_start_goal_distance_m:g}")
        return self


class LibraryConfig(StrictModel):
    """Mother set: curvature ramps kappa(s) = k0 + (k1 - k0) s / L on a levels x levels grid.

    The diagonal k0 = k1 are the constant-curvature arcs; the rest vary linearly (clothoid
    segments). ``n_curvature_levels ** 2`` paths, at least 529 (>= 500).
    """

    length_m: Metres = Field(10.0, description="Arc length of every library path, in metres (rounded to whole map cells); at most 1024 cells (MAX_SPAN_CELLS: every path is sampled once per cell).")
    max_curvature_per_m: float = Field(0.4, gt=0.0, le=1000.0, description="Largest absolute start and end curvature of a path, in 1/m; at most 1000.")
    n_curvature_levels: int = Field(31, ge=23, le=101, description="Levels, evenly from -max to +max, that k0 and k1 each take.")

    @property
    def n_paths(self) -> int:
        return self.n_curvature_levels**2


class TextonConfig(StrictModel):
    n_textons: int = Field(25, ge=2, le=256, description="Textons (k-means clusters) of the shared codebook: the length of each histogram.")
    filter_scales_px: list[Annotated[float, Field(gt=0.0, le=MAX_SIGMA_CELLS)]] = Field(
        default_factory=lambda: [1.0, 2.0, 4.0], min_length=1, max_length=16, description="Gaussian scales (sigma, in pixels) of the filter bank; 6 responses per scale. At most 16 scales, each at most 256 pixels (MAX_SIGMA_CELLS)."
    )
    n_fit_pixels: int = Field(20000, ge=100, le=2_000_000)
    """Pixels sampled from the training maps to fit k-means (once, shared by all maps); at most
    2e6 (k-means on 2e6 x 18 filter responses)."""
    kmeans_n_init: int = Field(2, ge=1, le=100, description="k-means restarts when the codebook is fitted (scikit-learn's n_init); at most 100.")


class PaperFeatures(StrictModel):
    """The paper's features: world-frame texton histogram of the patch around the rover."""

    kind: Literal["paper"] = "paper"
    patch_radius_m: Metres = Field(10.0, description="Radius of the patch around the rover whose texton histogram is the feature vector, in metres; at most 1024 cells (MAX_SPAN_CELLS).")
    per_action: bool = False
    """Also give per-path features F (see :class:`RoverFrameFeatures`)."""


class RoverFrameFeatures(StrictModel):
    """Texton histograms in rover-frame sectors (ahead, left, right; per range band), plus the
    goal's bearing (cos, sin) and distance relative to the heading."""

    kind: Literal["rover_frame"] = "rover_frame"
    range_bands_m: list[Metres] = Field(default_factory=lambda: [10.0], min_length=1, max_length=16)
    """Outer radii of the range bands, increasing; at most 16 bands, the last at most 1024 cells
    (MAX_SPAN_CELLS)."""
    goal_distance_scale_m: Metres = Field(50.0, description="The goal distance feature is the distance over this, capped at 4, in metres.")
    per_action: bool = False
    """Also give per-path features F (n_paths x (n_textons + 2)): the texton histogram of the
    cells under each path, its progress towards the goal (distance gained / length) and the
    cosine between its end heading and the goal's direction from its end. Appearance and
    geometry only, never the cost map. F is n_paths times larger than X: opt in."""

    @model_validator(mode="after")
    def _increasing(self) -> RoverFrameFeatures:
        if any(b <= a for a, b in zip(self.range_bands_m, self.range_bands_m[1:])):
            raise ValueError(f"range_bands_m: must increase; found {self.range_bands_m}")
        return self


FeatureConfig = Annotated[PaperFeatures | RoverFrameFeatures, Field(discriminator="kind")]


class TrainingStatesConfig(StrictModel):
    """Rover states for learning: runs on the maps of a split, visited by these policies."""

    visit_policies: list[Literal["oracle", "green_kelly", "random"]] = Field(
        default_factory=lambda: ["oracle", "green_kelly", "random"], min_length=1, description="Policies whose runs visit the training states, taken in turn, one per run."
    )
    visit_n_paths: int = Field(30, ge=1, le=100_000)
    """Budget N of the visiting Green–Kelly and random policies."""
    states_per_run: int = Field(8, ge=1, le=10_000)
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

    path_factor: float = Field(1.5, ge=1.0, le=1e6, description="Factor on max(worst finite path cost, cost-to-go + length x highest mobility cost), charged for a lethal path.")
    run_cost_to_go_factor: float = Field(2.0, ge=1.0, le=1e6, description="Factor on the cost-to-go from where a failed run stopped, added to what it drove.")


class NavigationConfig(StrictModel):
    """The navigation domain section of a scenario."""

    kind: Literal["navigation"] = "navigation"
    terrain_classes: list[TerrainClass] = Field(
        default_factory=default_terrain_classes, min_length=1, max_length=256, description="Terrain classes (at most 256): the look and the cost per metre of each."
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
        from toolbox.navigation import map_files

        second = source.map_key
        try:
            if isinstance(source, ClassMapFiles):
                map_files.load_class_map_files(source, self.terrain_classes)
            else:
                map_files.load_cost_map_files(source)
        except map_files.MapFileError as error:  # its message starts with the file's path
            text = str(error)
            for key in (second, "overhead_png"):
                if text.startswith(prefix := f"{getattr(source, key)}: "):
                    raise ValueError(f"map.{key}: {text[len(prefix):]}") from None
            raise ValueError(f"map.{second}: {text}") from None
        return self

    @model_validator(mode="after")
    def _lengths_fit_the_cells(self) -> NavigationConfig:
        """Lengths counted in map cells: what a path, a patch and a texture span, and whether
        starts and goals fit on a procedural map."""
        cell = self.map.cell_size_m
        features = self.features
        spans = [("library.length_m", self.library.length_m),
                 ("features.patch_radius_m", features.patch_radius_m) if isinstance(features, PaperFeatures)
                 else (f"features.range_bands_m.{len(features.range_bands_m) - 1}", features.range_bands_m[-1])]
        for key, metres in spans:
            if metres / cell > MAX_SPAN_CELLS:
                raise ValueError(f"{key}: {metres:g} m is {metres / cell:.3g} cells of {cell:g} m; "
                                 f"at most {MAX_SPAN_CELLS} cells")
        if isinstance(self.map, ProceduralMap):
            for i, terrain_class in enumerate(self.terrain_classes):
                if terrain_class.texture_period_m / cell > 2 * MAX_SIGMA_CELLS:
                    raise ValueError(f"terrain_classes.{i}.texture_period_m: at most "
                                     f"{2 * MAX_SIGMA_CELLS:g} cells ({2 * MAX_SIGMA_CELLS * cell:g} m)"
                                     f"; found {terrain_class.texture_period_m:g}")
        if isinstance(self.map, ProceduralMap):  # map files: when the domain reads them
            if (problem := self.start_goal_problem(self.map.size_cells, self.map.size_cells)):
                raise ValueError(f"{'.'.join(problem[0])}: {problem[1]}")
        return self

    def start_goal_problem(self, width: int, height: int) -> tuple[tuple[str, ...], str] | None:
        """Why no start and goal fit on a map of ``width`` x ``height`` cells inside
        ``rover.margin_m`` (None when some may): the key path in this section and a message."""
        rover, cell = self.rover, self.map.cell_size_m
        inner = (width * cell - 2 * rover.margin_m, height * cell - 2 * rover.margin_m)
        if min(inner) <= 0:
            return (("rover", "margin_m"), f"{rover.margin_m:g} m from every border leaves no room "
                    f"on a map of {width * cell:g} x {height * cell:g} m")
        diagonal = (inner[0] ** 2 + inner[1] ** 2) ** 0.5
        for key, needed in (("min_start_goal_distance_m", rover.min_start_goal_distance_m),
                            ("goal_radius_m", 1.01 * rover.goal_radius_m)):
            if needed > diagonal:
                return (("rover", key), f"no start and goal {needed:g} m apart fit on the map (its "
                        f"diagonal inside margin_m is {diagonal:.4g} m)")
        return None

    def workload(self) -> Workload:
        """What one rover state costs (``toolbox.workload``): every library path stores its
        outcomes (and, with ``features.per_action``, n_textons + 2 features); the state its
        context features; a closed-loop run takes at most ``rover.max_steps`` steps."""
        n_textons, features = self.textons.n_textons, self.features
        per_path = 3 + (n_textons + 2 if features.per_action else 0)
        context = n_textons if isinstance(features, PaperFeatures) else 3 * len(features.range_bands_m) * n_textons + 3
        return Workload(actions=self.library.n_paths, actions_from="domain.library.n_curvature_levels²",
                        numbers_per_evaluation=per_path,
                        numbers_from="3 outcomes" + (" + domain.textons.n_textons + 2" if features.per_action else ""),
                        numbers_per_environment=context,
                        features_per_action=n_textons + 2 if features.per_action else 0,
                        steps_per_run=self.rover.max_steps,
                        steps_from="domain.rover.max_steps")


__all__ = [  # the map sources live in toolbox.navigation.map_config and are named here too
    "MAP_SIDE_PIXELS", "BlobObstacles", "ClassMapFiles", "CostMapFiles", "FailurePenaltyConfig",
    "FeatureConfig", "LegendEntry", "LibraryConfig", "MapSource", "NavigationConfig",
    "PaperFeatures", "ProceduralMap", "RectangleObstacles", "RoadConfig", "RoverConfig",
    "RoverFrameFeatures", "TerrainClass", "TextonConfig", "TrainingStatesConfig",
    "VegetationConfig", "default_terrain_classes"]
