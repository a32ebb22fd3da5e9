"""The navigation domain as the pipeline sees it (:class:`toolbox.domain.Domain`).

An environment is a :class:`RoverState` (which map, the rover's pose, the goal): plain,
picklable data. States for learning come from rover runs on the maps of a split: environment
``i`` of a split is state ``i % states_per_run`` of run ``i // states_per_run``, a run on map
``run % n_maps`` between a random start and goal, driven by one of the visiting policies
(oracle, Green–Kelly, random). ``evaluate`` costs library paths from the state (the paper's
best-cost objective: cost = cost map along the path + cost-to-go at its end); ``features``
returns the texton context vector. :meth:`NavigationDomain.closed_loop` drives the rover on
held-out maps with fitted policies and the built-in baselines.

Everything random derives from ``random_seed`` through :class:`numpy.random.SeedSequence`
spawn keys, so a worker process that builds its own domain from the same config gets the
same maps, runs and states. The ``seed`` argument of :meth:`environment` is not needed for
that and is ignored (the states of one run share the run's seed).
"""

from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.domain import SPLITS, Evaluation, Features, Policy
from toolbox.navigation.config import (
    ClassMapFiles,
    CostMapFiles,
    NavigationConfig,
    PaperFeatures,
    ProceduralMap,
)
from toolbox.navigation.cost_to_go import CostToGoGraph
from toolbox.navigation.green_kelly import green_kelly_order
from toolbox.navigation.library import GoalField, PathCoster, PathLibrary, build_library
from toolbox.navigation.rover import Chooser, RunResult, run_rover
from toolbox.navigation.terrain import (
    TerrainMap,
    generate_map,
    load_class_map_files,
    load_cost_map_files,
)
from toolbox.navigation.textons import (
    PaddedLabels,
    PathHistograms,
    SectorHistograms,
    TextonModel,
    WorldPatchHistogram,
)

BUILTIN_POLICIES = ("green_kelly", "random_order", "oracle")
_SPLIT_CODE = {"train": 0, "test": 1}
_MAP, _TRAIN_RUN, _CLOSED_RUN, _CLOSED_RANDOM, _TEXTONS = 0, 1, 2, 3, 4
_EVALUATION_VERSION = 1


@dataclass(frozen=True)
class RoverState:
    """One rover state: the environment of the navigation domain."""

    split: str
    map_index: int
    pose: tuple[float, float, float]
    """(x_m, y_m, heading_rad) in the map's world frame."""
    goal_m: tuple[float, float]
    run_index: int = -1
    """The run the state comes from (-1 for a state made by hand)."""
    step: int = 0
    """Position of the state among its run's usable states (those with a non-lethal path)."""


@dataclass
class _MapData:
    terrain: TerrainMap
    graph: CostToGoGraph
    coster: PathCoster
    allowed: np.ndarray
    """(H, W) cells where starts and goals may be placed."""
    labels: PaddedLabels | None = None


class NavigationDomain:
    """The grid rover on terrain maps (see the module docstring)."""

    def __init__(self, config: NavigationConfig, random_seed: int) -> None:
        self.config = config
        self.random_seed = int(random_seed)
        self.library: PathLibrary = build_library(config.library, config.map.cell_size_m)
        self._gk_order: np.ndarray | None = None
        self._maps: dict[tuple[str, int], _MapData] = {}
        self._goals: OrderedDict[tuple, GoalField] = OrderedDict()
        self._runs: OrderedDict[tuple[str, int], list[RoverState]] = OrderedDict()
        self._oracle_runs: dict[tuple[str, int, bool], dict] = {}
        self._textons: TextonModel | None = None
        n_textons = config.textons.n_textons
        if isinstance(config.features, PaperFeatures):
            self._histogram: WorldPatchHistogram | SectorHistograms = WorldPatchHistogram(
                config.features.patch_radius_m, config.map.cell_size_m, n_textons)
        else:
            self._histogram = SectorHistograms(config.features.range_bands_m,
                                               config.map.cell_size_m, n_textons)
        self._path_histograms = PathHistograms(self.library.points_m[:, 1:],
                                               config.map.cell_size_m, n_textons)

    # ---------------------------------------------------------------- Domain protocol

    def action_ids(self) -> list[str]:
        return self.library.ids()

    @property
    def evaluation_batch(self) -> int:
        """Environments evaluated in one task: the states of one run share the run."""
        return self.config.training_states.states_per_run

    def reference_ids(self) -> list[str]:
        return []

    def evaluation_key(self) -> Mapping[str, Any]:
        config = self.config.model_dump(mode="json")
        files = {}
        for key in ("overhead_png", "class_map_png", "cost_map_png"):
            if key in config["map"]:  # a map file counts by its content, not where it lies
                path = Path(config["map"][key])
                files[key] = hashlib.sha256(path.read_bytes()).hexdigest()
                config["map"][key] = path.name
        return {"domain": "navigation", "version": _EVALUATION_VERSION,
                "random_seed": self.random_seed, "config": config, "files": files}

    def environment(self, split: str, index: int, seed: np.random.SeedSequence | None = None
                    ) -> RoverState:
        self._check_split(split)
        if index < 0:
            raise ValueError(f"The 'index' parameter must be >= 0. Got {index} instead.")
        per_run = self.config.training_states.states_per_run
        return self.run_states(split, index // per_run)[index % per_run]

    def evaluate(self, environment: RoverState, action_ids: Sequence[str]) -> list[Evaluation]:
        start = time.perf_counter()
        indices = self._indices_of(action_ids)
        data = self._map(environment.split, environment.map_index)
        goal = self.goal_field(environment.split, environment.map_index, environment.goal_m)
        pose = np.asarray(environment.pose)
        costs = data.coster.cost(pose, goal)  # the whole library: the failure cost needs it
        failure_cost = self._failure_cost(costs.cost, data.coster.cost_to_go_at(goal, pose[:2]),
                                          data.terrain, goal)
        elapsed = (time.perf_counter() - start) / max(len(indices), 1)
        evaluations = []
        for i in indices:
            if costs.lethal[i]:
                status = "lethal" if not np.isfinite(costs.integral[i]) else "end_cut_off"
                evaluations.append(Evaluation(cost=failure_cost, success=False, time_s=elapsed,
                                              status=status))
            else:
                status = "goal" if costs.goal_sample[i] > 0 else "ok"
                evaluations.append(Evaluation(cost=float(costs.cost[i]), success=True,
                                              time_s=elapsed, status=status))
        return evaluations

    def features(self, environment: RoverState) -> Features:
        return self.state_features(environment.split, environment.map_index,
                                   np.asarray(environment.pose), np.asarray(environment.goal_m))

    def state_features(self, split: str, map_index: int, pose: np.ndarray,
                       goal_xy_m: np.ndarray, per_action: bool = True) -> Features:
        """Features of the rover at ``pose`` heading for ``goal_xy_m`` (X, and F if asked by
        the config and by ``per_action``: a policy that reads only X need not pay for F)."""
        x = self.context_features(split, map_index, pose, goal_xy_m)
        if not (self.config.features.per_action and per_action):
            return Features(X=x)
        return Features(X=x, F=self.action_features(split, map_index, pose, goal_xy_m))

    def action_features(self, split: str, map_index: int, pose: np.ndarray,
                        goal_xy_m: np.ndarray) -> np.ndarray:
        """(n_paths, n_textons + 2) per-path features (see ``RoverFrameFeatures.per_action``)."""
        histograms, end_x, end_y = self._path_histograms(self._labels(split, map_index), pose)
        goal = np.asarray(goal_xy_m, dtype=float)
        progress = ((np.hypot(*(pose[:2] - goal)) - np.hypot(end_x - goal[0], end_y - goal[1]))
                    / self.config.library.length_m)
        to_goal = np.arctan2(goal[1] - end_y, goal[0] - end_x)
        alignment = np.cos(to_goal - (pose[2] + self.library.headings_rad[:, -1]))
        return np.concatenate([histograms, progress[:, None], alignment[:, None]], axis=1)

    # ---------------------------------------------------------------- closed loop

    def closed_loop(self, split: str, indices: list[int], policies: Mapping[str, Policy],
                    n_slots: int, *, record_paths: bool = True,
                    builtins: Sequence[str] = BUILTIN_POLICIES) -> dict:
        """Drive the rover from the start/goal pairs ``indices`` of ``split`` with each policy.

        ``policies`` maps a method name to a fitted policy (Features of the current state ->
        ordered library indices; the first ``n_slots`` are costed each step). The built-in
        ``green_kelly`` (first n_slots of the Green–Kelly order), ``random_order`` (n_slots
        random paths each step) and ``oracle`` (the whole library every step) run beside
        them on the same pairs (``builtins`` picks which: the oracle does not depend on
        ``n_slots``, so a study over several N needs it once). Indices are independent: split
        them over worker processes freely. Returns JSON-able data::

            {"split", "n_slots", "library_size", "methods": [...],
             "runs": [{"index", "map_index", "start_pose": [x, y, heading], "goal_m": [x, y],
                       "start_cost_to_go",
                       "results": {method: {"traversal_cost", "driven_cost", "success",
                                            "status", "steps", "remaining_cost_to_go",
                                            "path_m": [[x, y], ...]}}}]}
        """
        self._check_split(split)
        if n_slots < 1:
            raise ValueError(f"The 'n_slots' parameter must be >= 1. Got {n_slots} instead.")
        clash = sorted(set(policies) & set(BUILTIN_POLICIES))
        if clash:
            raise ValueError(f"policy names {clash} are reserved for the built-in policies "
                             f"{list(BUILTIN_POLICIES)}: rename them")
        unknown = sorted(set(builtins) - set(BUILTIN_POLICIES))
        if unknown:
            raise ValueError(f"unknown built-in policies {unknown}; choose from "
                             f"{list(BUILTIN_POLICIES)}")
        methods = list(policies) + [b for b in BUILTIN_POLICIES if b in builtins]
        runs = []
        for index in indices:
            map_index, start, goal = self.closed_loop_pair(split, int(index))
            data = self._map(split, map_index)
            record: dict[str, Any] = {
                "index": int(index), "map_index": map_index,
                "start_pose": [float(v) for v in start],
                "goal_m": [float(v) for v in goal.goal_xy_m],
                "start_cost_to_go": data.coster.cost_to_go_at(goal, start[:2]),
                "results": {},
            }
            for name in methods:
                if name == "oracle":  # it costs the whole library: its run does not depend on N
                    key = (split, int(index), record_paths)
                    if key not in self._oracle_runs:
                        chooser = self._chooser(name, None, n_slots, split, map_index, goal, None)
                        result = run_rover(data.coster, goal, start, chooser, self.config.rover,
                                           self.config.failure_penalty)
                        self._oracle_runs[key] = _result_json(result, record_paths)
                    record["results"][name] = self._oracle_runs[key]
                    continue
                random_rng = np.random.default_rng(
                    self._seed(_CLOSED_RANDOM, _SPLIT_CODE[split], int(index)))
                chooser = self._chooser(name, policies.get(name), n_slots, split, map_index,
                                        goal, random_rng)
                result = run_rover(data.coster, goal, start, chooser, self.config.rover,
                                   self.config.failure_penalty)
                record["results"][name] = _result_json(result, record_paths)
            runs.append(record)
        return {"split": split, "n_slots": int(n_slots), "library_size": self.library.n_paths,
                "methods": methods, "runs": runs}

    def closed_loop_pair(self, split: str, index: int) -> tuple[int, np.ndarray, GoalField]:
        """(map index, start pose, goal field) of closed-loop run ``index`` of ``split``."""
        map_index = index % self.n_maps(split)
        rng = np.random.default_rng(self._seed(_CLOSED_RUN, _SPLIT_CODE[split], index))
        start, goal = self.sample_start_goal(split, map_index, rng)
        return map_index, start, goal

    # ---------------------------------------------------------------- states and runs

    def run_states(self, split: str, run_index: int) -> list[RoverState]:
        """The ``states_per_run`` states picked from training-state run ``run_index``."""
        key = (split, run_index)
        if key in self._runs:
            self._runs.move_to_end(key)
            return self._runs[key]
        settings = self.config.training_states
        map_index, start, goal, rng = self._training_pair(split, run_index)
        policy = settings.visit_policies[run_index % len(settings.visit_policies)]
        name = {"oracle": "oracle", "green_kelly": "green_kelly", "random": "random_order"}[policy]
        chooser = self._chooser(name, None, settings.visit_n_paths, split, map_index, goal, rng)
        states = self._states_of_run(split, run_index, map_index, start, goal, chooser)
        self._runs[key] = states
        if len(self._runs) > 64:
            self._runs.popitem(last=False)
        return states

    def policy_states(self, split: str, run_indices: Sequence[int], policy: Policy,
                      n_slots: int) -> list[RoverState]:
        """States a fitted policy visits from the start/goal pairs of training-state runs
        ``run_indices`` (``states_per_run`` per run), for DAgger-style rounds."""
        self._check_split(split)
        states: list[RoverState] = []
        for run_index in run_indices:
            map_index, start, goal, rng = self._training_pair(split, int(run_index))
            chooser = self._chooser("policy", policy, n_slots, split, map_index, goal, rng)
            states += self._states_of_run(split, int(run_index), map_index, start, goal, chooser)
        return states

    def _training_pair(self, split: str, run_index: int
                       ) -> tuple[int, np.ndarray, GoalField, np.random.Generator]:
        map_index = run_index % self.n_maps(split)
        rng = np.random.default_rng(self._seed(_TRAIN_RUN, _SPLIT_CODE[split], run_index))
        start, goal = self.sample_start_goal(split, map_index, rng)
        return map_index, start, goal, rng

    def _states_of_run(self, split: str, run_index: int, map_index: int, start: np.ndarray,
                       goal: GoalField, chooser: Chooser) -> list[RoverState]:
        data = self._map(split, map_index)
        result = run_rover(data.coster, goal, start, chooser, self.config.rover,
                           self.config.failure_penalty)
        # states worth learning from: the poses before a step (the rover left each of them on
        # a path that was not lethal, so every one has a usable library path)
        poses = list(result.poses[:-1])
        if not poses:
            poses = [result.poses[0]]
        picks = np.round(np.linspace(0, len(poses) - 1,
                                     self.config.training_states.states_per_run)).astype(int)
        goal_m = (float(goal.goal_xy_m[0]), float(goal.goal_xy_m[1]))
        return [RoverState(split=split, map_index=map_index,
                           pose=(float(poses[k][0]), float(poses[k][1]), float(poses[k][2])),
                           goal_m=goal_m, run_index=run_index, step=int(k)) for k in picks]

    def sample_start_goal(self, split: str, map_index: int, rng: np.random.Generator
                          ) -> tuple[np.ndarray, GoalField]:
        """A start pose and a goal on non-lethal cells, at least the minimum distance apart,
        with the goal reachable from the start."""
        data = self._map(split, map_index)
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

    # ---------------------------------------------------------------- maps, goals, features

    def n_maps(self, split: str) -> int:
        self._check_split(split)
        source = self.config.map
        if isinstance(source, ProceduralMap):
            return source.n_train_maps if split == "train" else source.n_test_maps
        return 1

    def terrain(self, split: str, map_index: int) -> TerrainMap:
        return self._map(split, map_index).terrain

    def goal_field(self, split: str, map_index: int, goal_xy_m: Sequence[float]) -> GoalField:
        key = (split, map_index, float(goal_xy_m[0]), float(goal_xy_m[1]))
        if key in self._goals:
            self._goals.move_to_end(key)
            return self._goals[key]
        data = self._map(split, map_index)
        goal_xy = np.asarray(goal_xy_m, dtype=float)
        row, col = data.terrain.cell_of(goal_xy)
        field = data.coster.goal_field(goal_xy, self.config.rover.goal_radius_m,
                                       data.graph.cost_to_go((int(row), int(col))),
                                       self.config.rover.heading_penalty_m)
        self._goals[key] = field
        if len(self._goals) > 16:
            self._goals.popitem(last=False)
        return field

    def green_kelly_order(self) -> np.ndarray:
        if self._gk_order is None:
            self._gk_order = green_kelly_order(self.library.points_m)
        return self._gk_order

    def texton_model(self) -> TextonModel:
        """The k-means codebook, fitted once on the training maps (lazily)."""
        if self._textons is None:
            settings = self.config.textons
            seed = self._seed(_TEXTONS).generate_state(1)[0]
            images, masks = [], []
            for m in range(self.n_maps("train")):
                data = self._map("train", m)
                images.append(data.terrain.overhead_rgb)
                masks.append(self._region("train", data.terrain))
            self._textons = TextonModel(settings.n_textons, settings.filter_scales_px,
                                        settings.n_fit_pixels, settings.kmeans_n_init,
                                        int(seed)).fit(images, masks)
        return self._textons

    def texton_labels(self, split: str, map_index: int) -> np.ndarray:
        """(H, W) texton label map of one map (for the report)."""
        labels = self._labels(split, map_index)
        return labels.padded[labels.pad:-labels.pad, labels.pad:-labels.pad]

    def context_features(self, split: str, map_index: int, pose: np.ndarray,
                         goal_xy_m: np.ndarray) -> np.ndarray:
        histogram = self._histogram(self._labels(split, map_index), pose)
        if isinstance(self.config.features, PaperFeatures):
            return histogram
        dx, dy = goal_xy_m[0] - pose[0], goal_xy_m[1] - pose[1]
        bearing = np.arctan2(dy, dx) - pose[2]
        distance = min(np.hypot(dx, dy) / self.config.features.goal_distance_scale_m, 4.0)
        return np.concatenate([histogram, [np.cos(bearing), np.sin(bearing), distance]])

    @property
    def n_features(self) -> int:
        extra = 0 if isinstance(self.config.features, PaperFeatures) else 3
        return self._histogram.n_features + extra

    def candidate_paths_m(self, state: RoverState, indices: Sequence[int]) -> np.ndarray:
        """(N, S + 1, 2) world samples of library paths from a state (for drawing)."""
        return self.library.world_points(np.asarray(state.pose), np.asarray(indices))

    # ---------------------------------------------------------------- internals

    def _seed(self, *key: int) -> np.random.SeedSequence:
        return np.random.SeedSequence(self.random_seed, spawn_key=tuple(int(k) for k in key))

    @staticmethod
    def _check_split(split: str) -> None:
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; choose from {list(SPLITS)}")

    def _indices_of(self, action_ids: Sequence[str]) -> list[int]:
        if not hasattr(self, "_id_index"):
            self._id_index = {a: i for i, a in enumerate(self.action_ids())}
        indices = []
        for a in action_ids:
            if a not in self._id_index:
                raise ValueError(f"unknown action id {a!r}; library ids run from "
                                 f"{self.action_ids()[0]!r} to {self.action_ids()[-1]!r}")
            indices.append(self._id_index[a])
        return indices

    def _map(self, split: str, map_index: int) -> _MapData:
        key = (split, map_index)
        if key not in self._maps:
            self._check_split(split)
            if not 0 <= map_index < self.n_maps(split):
                raise ValueError(f"map index {map_index} out of range for split {split!r} "
                                 f"({self.n_maps(split)} maps)")
            source = self.config.map
            classes = self.config.terrain_classes
            if isinstance(source, ProceduralMap):
                terrain = generate_map(source, classes,
                                       self._seed(_MAP, _SPLIT_CODE[split], map_index))
            elif isinstance(source, ClassMapFiles):
                terrain = load_class_map_files(source, classes)
            else:
                assert isinstance(source, CostMapFiles)
                terrain = load_cost_map_files(source)
            region = self._region(split, terrain)
            margin = int(np.ceil(self.config.rover.margin_m / terrain.cell_size_m))
            allowed = region & ~terrain.lethal
            inner = np.zeros_like(allowed)
            height, width = allowed.shape
            inner[margin:height - margin, margin:width - margin] = True
            self._maps[key] = _MapData(terrain=terrain,
                                       graph=CostToGoGraph(terrain.cost_per_m, terrain.cell_size_m),
                                       coster=PathCoster(self.library, terrain),
                                       allowed=allowed & inner)
        return self._maps[key]

    def _region(self, split: str, terrain: TerrainMap) -> np.ndarray:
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

    def _labels(self, split: str, map_index: int) -> PaddedLabels:
        data = self._map(split, map_index)
        if data.labels is None:
            labels = self.texton_model().labels(data.terrain.overhead_rgb)
            # padded by the paths' reach: per-path lookups from an on-map pose need no clamping
            data.labels = PaddedLabels(labels, self.config.textons.n_textons,
                                       pad=self._path_histograms.reach_cells + 1)
        return data.labels

    def _failure_cost(self, all_costs: np.ndarray, cost_to_go_here: float, terrain: TerrainMap,
                      goal: GoalField) -> float:
        finite = all_costs[np.isfinite(all_costs)]
        if not np.isfinite(cost_to_go_here):
            reachable = goal.cost_to_go[np.isfinite(goal.cost_to_go)]
            cost_to_go_here = float(reachable.max()) if reachable.size else 0.0
        floor = cost_to_go_here + self.config.library.length_m * terrain.max_finite_cost_per_m
        worst = float(finite.max()) if finite.size else 0.0
        return self.config.failure_penalty.path_factor * max(worst, floor)

    def _chooser(self, name: str, policy: Policy | None, n_slots: int, split: str,
                 map_index: int, goal: GoalField, rng: np.random.Generator) -> Chooser:
        n_paths = self.library.n_paths
        if name == "oracle":
            everything = np.arange(n_paths)
            return lambda pose, step: everything
        if name == "green_kelly":
            first = self.green_kelly_order()[:n_slots]
            return lambda pose, step: first
        if name == "random_order":
            count = min(n_slots, n_paths)
            return lambda pose, step: rng.choice(n_paths, size=count, replace=False)
        if policy is None:
            raise ValueError(f"unknown policy {name!r}")
        goal_xy = goal.goal_xy_m
        # a policy that says it reads only context features (features == "X") gets no F
        wants_f = getattr(policy, "features", "F") != "X"

        def choose(pose: np.ndarray, step: int) -> np.ndarray:
            features = self.state_features(split, map_index, pose, goal_xy, per_action=wants_f)
            order = np.asarray(policy(features, n_slots), dtype=np.intp).ravel()[:n_slots]
            if order.size == 0 or order.min() < 0 or order.max() >= n_paths:
                raise ValueError(f"policy {name!r} returned indices outside 0..{n_paths - 1} "
                                 f"(or none): {order[:10]}")
            return order

        return choose


def _result_json(result: RunResult, record_paths: bool) -> dict:
    out = {"traversal_cost": float(result.traversal_cost), "driven_cost": float(result.driven_cost),
           "success": bool(result.success), "status": result.status, "steps": int(result.steps),
           "remaining_cost_to_go": float(result.remaining_cost_to_go)}
    if record_paths:
        out["path_m"] = np.round(result.poses[:, :2], 2).tolist()
        out["heading_rad"] = np.round(result.poses[:, 2], 3).tolist()
    return out
