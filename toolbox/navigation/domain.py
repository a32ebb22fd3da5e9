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

The maps and what derives from them live in :mod:`~toolbox.navigation.maps`; the choosers and
the closed loop in :mod:`~toolbox.navigation.driving`.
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

from toolbox.domain import ConfigError, Evaluation, Features, Policy
from toolbox.navigation.config import NavigationConfig, PaperFeatures, ProceduralMap
from toolbox.navigation.driving import BUILTIN_POLICIES, drive_closed_loop, make_chooser
from toolbox.navigation.green_kelly import green_kelly_order
from toolbox.navigation.library import GoalField, PathLibrary, build_library
from toolbox.navigation.maps import (
    CLOSED_RUN_STREAM,
    SPLIT_CODE,
    TRAIN_RUN_STREAM,
    MapData,
    Maps,
    check_split,
    seed_sequence,
)
from toolbox.navigation.rover import Chooser, run_rover
from toolbox.navigation.map_files import TerrainMap
from toolbox.navigation.textons import (
    PaddedLabels,
    PathHistograms,
    SectorHistograms,
    TextonModel,
    WorldPatchHistogram,
)
from toolbox.safe_files import MAX_REFERENCED_FILE_BYTES, read_bytes
from toolbox.scenario.schema import png_size

__all__ = ["BUILTIN_POLICIES", "NavigationDomain", "RoverState"]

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


class NavigationDomain:
    """The grid rover on terrain maps (see the module docstring)."""

    closed_loop_baseline = "green_kelly"
    closed_loop_info = {
        "baseline": "green_kelly",
        "metric": "traversal cost",
        "budget_label": "trajectories costed per step",
        "runs": "start and goal pairs on held-out maps",
        "display_names": {"green_kelly": "Green–Kelly", "oracle": "oracle (whole library)",
                          "random_order": "random order"},
        "colours": {"green_kelly": "#000000", "oracle": "#7f7f7f", "random_order": "#e377c2"},
        "dotted": ["oracle"],
    }
    """How a report describes the closed-loop runs (see :class:`toolbox.domain.ClosedLoopDomain`)."""

    def __init__(self, config: NavigationConfig, random_seed: int) -> None:
        self.config = config
        self.random_seed = int(random_seed)
        self.library: PathLibrary = build_library(config.library, config.map.cell_size_m)
        self._gk_order: np.ndarray | None = None
        self._runs: OrderedDict[tuple[str, int], list[RoverState]] = OrderedDict()
        self._oracle_runs: dict[tuple[str, int, bool], dict] = {}
        n_textons = config.textons.n_textons
        if isinstance(config.features, PaperFeatures):
            self._histogram: WorldPatchHistogram | SectorHistograms = WorldPatchHistogram(
                config.features.patch_radius_m, config.map.cell_size_m, n_textons)
        else:
            self._histogram = SectorHistograms(config.features.range_bands_m,
                                               config.map.cell_size_m, n_textons)
        self._path_histograms = PathHistograms(self.library.points_m[:, 1:],
                                               config.map.cell_size_m, n_textons)
        # labels padded by the paths' reach: per-path lookups from an on-map pose need no clamping
        self.maps = Maps(config, self.random_seed, self.library,
                         label_pad=self._path_histograms.reach_cells + 1)
        if not isinstance(config.map, ProceduralMap):  # a procedural map's was checked as it loaded
            if (problem := config.start_goal_problem(*png_size(config.map.overhead_png))) is not None:
                raise ConfigError(*problem)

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
        if config["map"].get("regimes", 0) is None:  # maps without regimes keep their old key
            del config["map"]["regimes"]
        files = {}
        for key in ("overhead_png", "class_map_png", "cost_map_png"):
            if key in config["map"]:  # a map file counts by its content, not where it lies
                path = Path(config["map"][key])
                files[key] = hashlib.sha256(read_bytes(path, MAX_REFERENCED_FILE_BYTES, "map file")).hexdigest()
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

    def environment_group(self, environment: RoverState) -> str:
        """States of one map are not independent: comparisons also resample whole maps."""
        return f"map {environment.map_index}"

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
        return drive_closed_loop(self, split, indices, policies, n_slots, record_paths, builtins,
                                 self._oracle_runs)

    def closed_loop_pair(self, split: str, index: int) -> tuple[int, np.ndarray, GoalField]:
        """(map index, start pose, goal field) of closed-loop run ``index`` of ``split``."""
        map_index = index % self.n_maps(split)
        rng = np.random.default_rng(self._seed(CLOSED_RUN_STREAM, SPLIT_CODE[split], index))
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
        chooser = make_chooser(self, name, None, settings.visit_n_paths, split, map_index, goal, rng)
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
            chooser = make_chooser(self, "policy", policy, n_slots, split, map_index, goal, rng)
            states += self._states_of_run(split, int(run_index), map_index, start, goal, chooser)
        return states

    def _training_pair(self, split: str, run_index: int
                       ) -> tuple[int, np.ndarray, GoalField, np.random.Generator]:
        map_index = run_index % self.n_maps(split)
        rng = np.random.default_rng(self._seed(TRAIN_RUN_STREAM, SPLIT_CODE[split], run_index))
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
        return self.maps.sample_start_goal(split, map_index, rng)

    # ---------------------------------------------------------------- maps, goals, features

    def n_maps(self, split: str) -> int:
        return self.maps.n_maps(split)

    def terrain(self, split: str, map_index: int) -> TerrainMap:
        return self.maps.get(split, map_index).terrain

    def goal_field(self, split: str, map_index: int, goal_xy_m: Sequence[float]) -> GoalField:
        return self.maps.goal_field(split, map_index, goal_xy_m)

    def green_kelly_order(self) -> np.ndarray:
        if self._gk_order is None:
            self._gk_order = green_kelly_order(self.library.points_m)
        return self._gk_order

    def texton_model(self) -> TextonModel:
        """The k-means codebook, fitted once on the training maps (lazily)."""
        return self.maps.texton_model()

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
        return seed_sequence(self.random_seed, *key)

    @staticmethod
    def _check_split(split: str) -> None:
        check_split(split)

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

    def _map(self, split: str, map_index: int) -> MapData:
        return self.maps.get(split, map_index)

    def _labels(self, split: str, map_index: int) -> PaddedLabels:
        return self.maps.labels(split, map_index)

    def _failure_cost(self, all_costs: np.ndarray, cost_to_go_here: float, terrain: TerrainMap,
                      goal: GoalField) -> float:
        finite = all_costs[np.isfinite(all_costs)]
        if not np.isfinite(cost_to_go_here):
            reachable = goal.cost_to_go[np.isfinite(goal.cost_to_go)]
            cost_to_go_here = float(reachable.max()) if reachable.size else 0.0
        floor = cost_to_go_here + self.config.library.length_m * terrain.max_finite_cost_per_m
        worst = float(finite.max()) if finite.size else 0.0
        return self.config.failure_penalty.path_factor * max(worst, floor)
