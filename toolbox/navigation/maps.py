"""The maps of the rover's splits and what is derived from them, built on first use and kept.

Per map: the terrain, its cost-to-go graph, the library's path coster, the cells where starts
and goals may lie and (once features need them) its texton labels. Beside them: goal fields
(a few recent ones), the texton codebook fitted on the training maps, and start/goal
placement. Everything random derives from the domain's ``random_seed`` through
:class:`numpy.random.SeedSequence` spawn keys whose first element names the stream.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolbox.domain import SPLITS
from toolbox.navigation.config import ClassMapFiles, CostMapFiles, NavigationConfig, ProceduralMap
from toolbox.navigation.cost_to_go import CostToGoGraph
from toolbox.navigation.library import GoalField, PathCoster, PathLibrary
from toolbox.navigation.map_files import TerrainMap, load_class_map_files, load_cost_map_files
from toolbox.navigation.terrain import generate_map
from toolbox.navigation.textons import PaddedLabels, TextonModel

SPLIT_CODE = {"train": 0, "test": 1}
# the random streams: the first element of every spawn key
MAP_STREAM, TRAIN_RUN_STREAM, CLOSED_RUN_STREAM, CLOSED_RANDOM_STREAM, TEXTON_STREAM = 0, 1, 2, 3, 4
_GOAL_FIELDS_KEPT = 16


def check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; choose from {list(SPLITS)}")


def seed_sequence(random_seed: int, *key: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(random_seed, spawn_key=tuple(int(k) for k in key))


@dataclass
class MapData:
    terrain: TerrainMap
    graph: CostToGoGraph
    coster: PathCoster
    allowed: np.ndarray
    """(H, W) cells where starts and goals may be placed."""
    labels: PaddedLabels | None = None


class Maps:
    """The maps of both splits of one navigation config (see the module docstring).

    ``label_pad`` pads the texton label maps by the library paths' reach in cells, so
    per-path lookups from an on-map pose need no clamping.
    """

    def __init__(self, config: NavigationConfig, random_seed: int, library: PathLibrary,
                 label_pad: int) -> None:
        self.config, self.random_seed, self.library = config, int(random_seed), library
        self.label_pad = int(label_pad)
        self._maps: dict[tuple[str, int], MapData] = {}
        self._goals: OrderedDict[tuple, GoalField] = OrderedDict()
        self._textons: TextonModel | None = None

    def n_maps(self, split: str) -> int:
        check_split(split)
        source = self.config.map
        if isinstance(source, ProceduralMap):
            return source.n_train_maps if split == "train" else source.n_test_maps
        return 1

    def get(self, split: str, map_index: int) -> MapData:
        """Map ``map_index`` of ``split``, built on first use."""
        key = (split, map_index)
        if key not in self._maps:
            check_split(split)
            if not 0 <= map_index < self.n_maps(split):
                raise ValueError(f"map index {map_index} out of range for split {split!r} "
                                 f"({self.n_maps(split)} maps)")
            source = self.config.map
            classes = self.config.terrain_classes
            if isinstance(source, ProceduralMap):
                terrain = generate_map(source, classes, seed_sequence(
                    self.random_seed, MAP_STREAM, SPLIT_CODE[split], map_index))
            elif isinstance(source, ClassMapFiles):
                terrain = load_class_map_files(source, classes)
            else:
                assert isinstance(source, CostMapFiles)
                terrain = load_cost_map_files(source)
            region = self.region(split, terrain)
            margin = int(np.ceil(self.config.rover.margin_m / terrain.cell_size_m))
            allowed = region & ~terrain.lethal
            inner = np.zeros_like(allowed)
            height, width = allowed.shape
            inner[margin:height - margin, margin:width - margin] = True
            self._maps[key] = MapData(terrain=terrain,
                                      graph=CostToGoGraph(terrain.cost_per_m, terrain.cell_size_m),
                                      coster=PathCoster(self.library, terrain),
                                      allowed=allowed & inner)
        return self._maps[key]

    def region(self, split: str, terrain: TerrainMap) -> np.ndarray:
        """Cells of the map that belong to ``split`` (all of a procedural map)."""
        region = np.ones(terrain.shape, dtype=bool)
        source = self.config.map
        if isinstance(source, (ClassMapFiles, CostMapFiles)):
            boundary = int(round(terrain.shape[1] * (1.0 - source.test_fraction)))
            if split == "train":
                region[:, boundary:] = False
            else:
                region[:, :boundary] = False
        return region

    def goal_field(self, split: str, map_index: int, goal_xy_m: Sequence[float]) -> GoalField:
        key = (split, map_index, float(goal_xy_m[0]), float(goal_xy_m[1]))
        if key in self._goals:
            self._goals.move_to_end(key)
            return self._goals[key]
        data = self.get(split, map_index)
        goal_xy = np.asarray(goal_xy_m, dtype=float)
        row, col = data.terrain.cell_of(goal_xy)
        field = data.coster.goal_field(goal_xy, self.config.rover.goal_radius_m,
                                       data.graph.cost_to_go((int(row), int(col))),
                                       self.config.rover.heading_penalty_m)
        self._goals[key] = field
        if len(self._goals) > _GOAL_FIELDS_KEPT:
            self._goals.popitem(last=False)
        return field

    def texton_model(self) -> TextonModel:
        """The k-means codebook, fitted once on the training maps (lazily)."""
        if self._textons is None:
            settings = self.config.textons
            seed = seed_sequence(self.random_seed, TEXTON_STREAM).generate_state(1)[0]
            images, masks = [], []
            for m in range(self.n_maps("train")):
                data = self.get("train", m)
                images.append(data.terrain.overhead_rgb)
                masks.append(self.region("train", data.terrain))
            self._textons = TextonModel(settings.n_textons, settings.filter_scales_px,
                                        settings.n_fit_pixels, settings.kmeans_n_init,
                                        int(seed)).fit(images, masks)
        return self._textons

    def labels(self, split: str, map_index: int) -> PaddedLabels:
        """The padded texton labels of one map (computed on first use)."""
        data = self.get(split, map_index)
        if data.labels is None:
            labels = self.texton_model().labels(data.terrain.overhead_rgb)
            data.labels = PaddedLabels(labels, self.config.textons.n_textons, pad=self.label_pad)
        return data.labels

    def sample_start_goal(self, split: str, map_index: int, rng: np.random.Generator
                          ) -> tuple[np.ndarray, GoalField]:
        """A start pose and a goal on non-lethal cells, at least the minimum distance apart,
        with the goal reachable from the start."""
        data = self.get(split, map_index)
        rover = self.config.rover
        cells = np.flatnonzero(data.allowed)
        if cells.size == 0:
            raise ValueError(f"no cell of map {map_index} ({split}) can hold a start or goal: "
                             "the map is all lethal or smaller than twice rover.margin_m")
        width = data.allowed.shape[1]
        centres = data.terrain.centre_of(cells // width, cells % width)
        for _ in range(100):
            goal_cell = int(rng.choice(cells))
            goal_xy = data.terrain.centre_of(goal_cell // width, goal_cell % width)
            goal = self.goal_field(split, map_index, goal_xy)
            distance = np.hypot(*(centres - goal_xy).T)
            ok = ((distance >= max(rover.min_start_goal_distance_m, rover.goal_radius_m * 1.01))
                  & (distance <= rover.max_start_goal_distance_m)
                  & np.isfinite(goal.cost_to_go.ravel()[cells]))
            candidates = np.flatnonzero(ok)
            needed = max(1, int(np.ceil(rover.start_min_free_paths_fraction * self.library.n_paths)))
            for _ in range(min(20, candidates.size)):
                start_xy = centres[int(rng.choice(candidates))]
                start = np.array([start_xy[0], start_xy[1], rng.uniform(-np.pi, np.pi)])
                if np.count_nonzero(~data.coster.cost(start, goal).lethal) >= needed:
                    return start, goal
        raise ValueError(
            f"could not place a start and a goal {rover.min_start_goal_distance_m}–"
            f"{rover.max_start_goal_distance_m} m apart on map {map_index} ({split}) in 100 "
            "tries: make the map larger, rover.min_start_goal_distance_m or "
            "rover.start_min_free_paths_fraction smaller")
