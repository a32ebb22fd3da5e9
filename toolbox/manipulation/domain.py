"""The manipulation domain as the pipeline sees it (:class:`toolbox.domain.Domain`).

An environment is a :class:`~toolbox.manipulation.scene.procedural.Scene` (plain data, it pickles).
Evaluating an action optimizes its seed with the configured local optimizer (numpy CHOMP or
Drake's KinematicTrajectoryOptimization), or plans with the RRTConnect fallback, and judges
the result in one way for all (:meth:`ManipulationDomain.judge`): certified, post-processed
(certified shortcuts, TOPPRA timing) and certified again. An evaluation's ``arrays`` hold the
final trajectory and, as one-element arrays, ``toppra_s`` / ``toppra_raw_s`` (TOPPRA durations
of the final and the raw path, never above their rest-to-rest timing; a post-processed
success adds ``toppra_bounded`` / ``toppra_raw_bounded``, the parts timed by that bound) and
``proxy_raw_s`` (the raw path's proxy; NaN on failure). A
query (:mod:`toolbox.manipulation.query`) leaves ``toppra_raw_s`` NaN, and without
post-processing also ``toppra_s``; its cost is then the raw path's proxy.
The Drake objects of a scene (plant, checker) are built inside the process that needs them
and cached there for the few scenes it is working on.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from toolbox.domain import ConfigError, Evaluation, Features
from toolbox.manipulation.optimize import chomp, trajopt
from toolbox.manipulation.seeds.approach import pre_goal
from toolbox.manipulation.judge.certify import Certifier, certify
from toolbox.manipulation.judge.collision import execution_time_s
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.config_key import config_for_key
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.features import context_features, seed_features, whole_seed_features
from toolbox.manipulation.query import QueryAnswers
from toolbox.manipulation.judge.postprocess import postprocess as run_postprocess
from toolbox.manipulation.judge.postprocess import stream_seed
from toolbox.manipulation.seeds.postures import seed_postures
from toolbox.manipulation.robot.plant import ADDED_SHAPES_MAX, SceneModel, build_scene_model, load_scene
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.scene.config import SceneFiles
from toolbox.manipulation.scene.shapes import obstacles_to_sdf
from toolbox.manipulation.scene.procedural import Scene, sample_scene
from toolbox.manipulation.optimize.self_collision import self_collision_pairs
from toolbox.manipulation.seeds.library import (
    STRAIGHT_LINE,
    Seed,
    Seeds,
    build_library,
    seed_ids,
    straight_line,
)
from toolbox.manipulation.seeds.library import FALLBACK

#: bump when a change in this folder changes the environments, the library, the features or
#: an evaluation's cost and success (a saved model must match it)
DOMAIN_VERSION = 2
#: bump when only the measures recorded beside cost and success change (the TOPPRA durations):
#: stored evaluations are recomputed, saved models stay valid
MEASURES_VERSION = 2
_MODEL_CACHE_SIZE = 4
#: the phases of an evaluation that :attr:`ManipulationDomain.phase_seconds` times
PHASES = ("optimize", "plan", "certify", "postprocess")


class ManipulationDomain(QueryAnswers):
    """An arm (any serial chain, ``domain.robot``) reaching a goal among obstacles."""

    report_wording = {"cost_label": "execution time", "cost_unit": "s"}
    """A seed's cost is the execution time of its final path at ``max_speed_rad_s``."""
    secondary_measures = {"proxy_raw_s": "1 rad/s proxy, raw (s)",
                          "toppra_s": "TOPPRA duration, post-processed (s)",
                          "toppra_raw_s": "TOPPRA duration, raw (s)"}
    """Execution time measured the other ways (``SecondaryMeasures``): the raw optimizer path's
    proxy, and time-parameterized (TOPPRA) durations of the final and of the raw path."""

    def __init__(self, config: ManipulationConfig, random_seed: int) -> None:
        self.config = config
        self.random_seed = random_seed
        self._kin = arm_kinematics(config.robot)
        self._postures = seed_postures(config, self._kin)
        self._self_pairs = None
        opt = config.optimizer
        if isinstance(opt, ChompConfig) and opt.self_collision_weight > 0.0:
            self._self_pairs = self_collision_pairs(config.robot)  # once, outside any timing
            if not len(self._self_pairs):
                raise ConfigError(("optimizer", "self_collision_weight"), "the robot has no "
                                  "pair of spheres the self-collision term could keep apart")
        if config.seeds.goal_approach_m > 0.0 and self._kin.n_joints < 6:
            raise ConfigError(("seeds", "goal_approach_m"), f"the goal approach holds the tool's "
                              f"orientation, which needs 6 or more planned joints (this arm has "
                              f"{self._kin.n_joints})")
        self._data, self._data_sha = None, None
        if config.seeds.library_file is not None:
            from toolbox.manipulation.seeds.data import load

            try:
                fractions, residuals, self._data_sha = load(config.seeds.library_file,
                                                            self._kin.joint_names)
            except (OSError, ValueError) as error:
                raise ConfigError(("seeds", "library_file"), str(error)) from None
            self._data = (fractions, residuals)
        self._models: OrderedDict[str, SceneModel] = OrderedDict()
        self._last_seeds: tuple[Scene, Seeds] | None = None
        self._loaded: SceneModel | None = None  # robot-only, holding one scene's obstacles
        self._loaded_key: str | None = None  # which scene's
        self._built: SceneModel | None = None  # robot and a large scene, parsed together
        self._built_key: str | None = None
        self._files_checked = False
        self.phase_seconds: dict[str, float] = dict.fromkeys(PHASES, 0.0)
        """Seconds this domain object has spent in each phase of its evaluations, summed over
        them (wall clock, never part of a result): where a seed's time goes, for benchmarks.
        "certify" includes ordering the edges by clearance for the first certificate."""

    # -- Domain protocol -------------------------------------------------------------------

    def action_ids(self) -> list[str]:
        return seed_ids(self.config.seeds, 0 if self._data is None else len(self._data[1]))

    def reference_ids(self) -> list[str]:
        return [STRAIGHT_LINE] + ([FALLBACK] if self.config.fallback.enabled else [])

    def evaluation_key(self) -> Mapping[str, Any]:
        return {
            "domain": "manipulation",
            "version": DOMAIN_VERSION,
            "measures": MEASURES_VERSION,
            "random_seed": self.random_seed,
            "config": config_for_key(self.config),
            **({"library_sha256": self._data_sha} if self._data_sha else {}),
        }

    def bundled_files(self) -> dict[tuple, str]:
        """A learned seed library and the mesh files of fixed obstacles travel with the saved
        model (``BundledFiles``). Scene files do not (a model-directive file names others)."""
        out: dict[tuple, str] = {}
        if self.config.seeds.library_file is not None:
            out[("seeds", "library_file")] = self.config.seeds.library_file
        for i, entry in enumerate(self.config.obstacles.fixed):
            if getattr(entry, "shape", None) == "mesh":
                out[("obstacles", "fixed", i, "file")] = entry.file
        return out

    def environment(self, split: str, index: int, seed: np.random.SeedSequence) -> Scene:
        if isinstance(self.config.scenes, SceneFiles):  # from files: the seed is not needed
            from toolbox.manipulation.scene.files import checked_scene

            return checked_scene(self, self.config.scenes, split, index)
        if self.config.scenes is not None:
            from toolbox.manipulation.scene.moveit import problem_scene

            return problem_scene(self.config.scenes, split, index, self._kin, self.config.robot)
        scene, model = sample_scene(self.config, split, index, seed)
        self._remember(scene, model)
        return scene

    def query_environment(self, files: list[str] | None = None, start=None, goal=None,
                          diagram=None) -> Scene:
        """One query's scene from a MoveIt scene + request, or from a Drake ``RobotDiagram``
        holding the robot and the obstacles (then ``start`` and ``goal`` are needed); the start
        and goal are checked against the limits and for collision."""
        from toolbox.manipulation.scene.queries import diagram_scene, query_scene

        if diagram is not None:
            return diagram_scene(self, diagram, start, goal)
        return query_scene(self, files or [], start, goal)

    def record_query(self, environment: Scene, result, path: str):
        """A meshcat recording of what one query listed, tried and executed."""
        from toolbox.manipulation.report.query import record_query

        return record_query(self, environment, result, path)

    def available_environments(self, split: str) -> int | None:
        """How many environments ``split`` has (None: as many as asked, drawn from seeds)."""
        if self.config.scenes is None:
            return None
        if isinstance(self.config.scenes, SceneFiles):  # every file parsed, start/goal checked
            from toolbox.manipulation.scene.files import check_all

            if not self._files_checked:
                check_all(self, self.config.scenes)
                self._files_checked = True
            return len(getattr(self.config.scenes, split))
        from toolbox.manipulation.scene.moveit import split_problems

        return len(split_problems(self.config.scenes)[split])

    def evaluate(self, environment: Scene, action_ids: Sequence[str]) -> list[Evaluation]:
        seeds = self.seeds(environment)
        known = set(seeds.ids()) | set(self.reference_ids())
        unknown = [a for a in action_ids if a not in known]
        if unknown:
            raise ValueError(f"unknown action ids {unknown}; choose from {sorted(known)}")
        return [self.evaluate_fallback(environment) if a == FALLBACK
                else self.evaluate_seed(environment, seeds.by_id(a)) for a in action_ids]

    def environment_group(self, environment: Scene) -> str:
        """Scenes of one family share their structure: comparisons are also made per family."""
        return environment.family

    def features(self, environment: Scene) -> Features:
        seeds = self.seeds(environment)
        boxes = environment.obstacle_set()
        rows = seed_features(self._kin, (seeds.straight, *seeds.library), environment.q_goal, boxes)
        F = rows[1:]  # one batched call: the straight line's row goes into the context
        if self.config.features.seed_clearance:
            F = np.hstack([F, whole_seed_features(self._kin, seeds.library, boxes)])
        X = context_features(self._kin, environment.goal_point(), environment.q_start,
                             environment.q_goal, seeds.straight, boxes, rows[0])
        return Features(X=X, F=F)

    # -- helpers the report and the benchmark use ------------------------------------------

    def seeds(self, environment: Scene) -> Seeds:
        """The scene's straight-line seed and its library seeds (in ``action_ids`` order);
        kept for the last scene asked for (a query asks for its features and then each seed)."""
        last = self._last_seeds
        if last is not None and last[0] is environment:
            return last[1]
        cfg = self.config.seeds
        q_pre = (pre_goal(self._kin, environment.q_goal, cfg.goal_approach_m,
                          np.array(cfg.goal_approach_axis)) if cfg.goal_approach_m else None)
        library = build_library(cfg, environment.q_start, environment.q_goal, self._kin.q_lower,
                                self._kin.q_upper, self._postures, self._data, q_pre)
        seeds = Seeds(straight=straight_line(environment.q_start, environment.q_goal,
                                             cfg.n_waypoints),
                      library=tuple(library))
        self._last_seeds = (environment, seeds)
        return seeds

    def tool_path(self, trajectory: np.ndarray) -> np.ndarray:
        """Tool point positions along a (n, joints) joint trajectory, (n, 3)."""
        return self._kin.tool_positions(np.asarray(trajectory, dtype=float))

    def scene_model(self, environment: Scene) -> SceneModel:
        """The scene's Drake objects: the model its sampling built (scenes drawn here keep
        theirs, cached), else one robot-only model per process with the scene's obstacles
        loaded into it (:func:`~toolbox.manipulation.robot.plant.load_scene`: the robot is parsed
        once, not per scene). A loaded model holds the last scene asked for. A scene of more
        than :data:`~toolbox.manipulation.robot.plant.ADDED_SHAPES_MAX` obstacles is parsed with the
        robot into a model of its own instead (the last such scene's is kept)."""
        key = self._model_key(environment)
        model = self._models.get(key)
        if model is not None:
            self._models.move_to_end(key)
            return model
        if len(environment.boxes) > ADDED_SHAPES_MAX:  # a large scene: built in one pass
            if self._built_key != key:
                self._built = self._built_key = None  # the last one's memory goes first
                self._built = build_scene_model(obstacles_to_sdf(environment.boxes, visuals=False),
                                                self.config.dense_check_step_rad, self.config.robot)
                self._built_key = key
            return self._built
        if self._loaded is None:
            self._loaded = build_scene_model(None, self.config.dense_check_step_rad,
                                             self.config.robot)
        if self._loaded_key != key:
            self._loaded_key = None  # until the new scene is in (a failed load leaves none)
            load_scene(self._loaded, environment.to_sdf())
            self._loaded_key = key
        return self._loaded

    def certifier(self, environment: Scene) -> Certifier:
        """A fresh certifier for one evaluation in this scene (its proofs are per evaluation)."""
        return Certifier(self.scene_model(environment), self.config.certification)

    def evaluate_seed(self, environment: Scene, seed: Seed, *, postprocess: bool = True,
                      report_measures: bool = True, query_key: str | None = None) -> Evaluation:
        """Optimize one seed; certify, post-process and certify the result again (see
        :meth:`judge` for the two keywords)."""
        t0 = time.perf_counter()
        certifier = self.certifier(environment)
        opt = self.config.optimizer
        t_opt = time.perf_counter()
        try:
            if isinstance(opt, ChompConfig):
                result = chomp.optimize(seed.waypoints, self._kin, environment.obstacle_set(), opt,
                                        self_pairs=self._self_pairs)
                trajectory, opt_status = result.trajectory, f"chomp {result.status} ({result.iterations} it)"
            else:
                result = trajopt.optimize(seed.waypoints, certifier.model, opt,
                                          self.config.seeds.n_waypoints)
                trajectory, opt_status = result.trajectory, result.status
        except RuntimeError as error:  # a solver that throws is a failed optimization
            self._phase("optimize", t_opt)
            return self._failure(seed.waypoints, f"optimizer error: {error}", t0)
        self._phase("optimize", t_opt)
        return self.judge(environment, seed.action_id, certifier, trajectory, opt_status, t0,
                          postprocess=postprocess, report_measures=report_measures,
                          query_key=query_key)

    def evaluate_fallback(self, environment: Scene, *, postprocess: bool = True,
                          report_measures: bool = True, query_key: str | None = None) -> Evaluation:
        """OMPL RRTConnect from start to goal, then the same judgement as every seed.

        ``cost`` is the execution time of its post-processed path (the penalty if it fails);
        ``time_s`` the planning and post-processing time: their sum is the measured cost of
        falling back. The keywords are :meth:`judge`'s.
        """
        from toolbox.manipulation.optimize import fallback  # the one file that imports ompl

        t0 = time.perf_counter()
        certifier = self.certifier(environment)
        seed = stream_seed(self.random_seed, query_key or environment.key,
                           FALLBACK).generate_state(1)[0]
        t_plan = time.perf_counter()
        result = fallback.plan(certifier, environment.q_start, environment.q_goal,
                               self._kin.q_lower, self._kin.q_upper, self.config.fallback,
                               seed=int(seed) % (2**31 - 1) + 1)
        self._phase("plan", t_plan)
        if not result.success:
            return self._failure(result.trajectory, result.status, t0)
        return self.judge(environment, FALLBACK, certifier, result.trajectory, result.status, t0,
                          postprocess=postprocess, report_measures=report_measures,
                          query_key=query_key)

    def judge(self, environment: Scene, action_id: str, certifier: Certifier,
              trajectory: np.ndarray, status: str, t0: float, *, postprocess: bool = True,
              report_measures: bool = True, query_key: str | None = None) -> Evaluation:
        """The one judgement of every planner's result: certify it, post-process it (certified
        shortcuts, TOPPRA timing), certify the final trajectory; cost = its proxy time.

        ``postprocess=False`` stops after the first certificate (the cost is then the raw
        path's proxy time); ``report_measures=False`` leaves out the raw path's TOPPRA timing,
        which only a report reads. Neither changes success or the post-processed path.
        ``query_key`` (a query's content key) keys the random streams instead of the scene's
        split and index, and adds the certified path, float64, as ``arrays["path"]``."""
        trajectory = np.asarray(trajectory, dtype=float)
        # least clear edges first: a colliding result is then rejected after a query or two
        mids = 0.5 * (trajectory[1:] + trajectory[:-1])
        t_phase = time.perf_counter()
        order = np.argsort(clearance(self._kin, mids, environment.obstacle_set()))
        raw = certify(certifier, trajectory, edge_order=order)
        t_phase = self._phase("certify", t_phase)
        if not raw.success:
            return self._failure(trajectory, f"{status}; {raw.status}", t0)
        if not postprocess:
            cost = float(execution_time_s(trajectory, self.config.max_speed_rad_s))
            nan = np.array([np.nan])
            return Evaluation(cost, True, time.perf_counter() - t0,
                              f"{status}; certified ({raw.queries} queries); not post-processed",
                              {"trajectory": trajectory.astype(np.float32), "toppra_s": nan,
                               "toppra_raw_s": nan, "proxy_raw_s": np.array([cost]),
                               **({"path": trajectory} if query_key else {})})
        post = run_postprocess(certifier, trajectory,
                               stream_seed(self.random_seed, query_key or environment.key, action_id),
                               self.config.postprocess, self.config.max_speed_rad_s,
                               time_raw=report_measures)
        t_phase = self._phase("postprocess", t_phase)
        final_traj, final = post.trajectory, certify(certifier, post.trajectory)
        self._phase("certify", t_phase)
        note = f"{post.shortcuts} shortcuts"
        if post.toppra_bounded or post.toppra_raw_bounded:
            note += (f"; rest-to-rest timing where TOPPRA failed or was slower: "
                     f"{post.toppra_bounded} part(s) of the path, {post.toppra_raw_bounded} raw")
        if not final.success:  # cannot happen with proven shortcuts; keep the raw path then
            final_traj, note = trajectory, f"post-processed path {final.status}: raw kept"
        cost = execution_time_s(final_traj, self.config.max_speed_rad_s)
        arrays = {"trajectory": final_traj.astype(np.float32), **post.arrays(),
                  **({"path": final_traj} if query_key else {})}
        return Evaluation(float(cost), True, time.perf_counter() - t0,
                          f"{status}; certified ({raw.queries} queries); {note}", arrays)

    def _failure(self, trajectory: np.ndarray, status: str, t0: float) -> Evaluation:
        nan = np.array([np.nan])
        arrays = {"trajectory": np.asarray(trajectory, dtype=np.float32),
                  "toppra_s": nan, "toppra_raw_s": nan, "proxy_raw_s": nan}
        return Evaluation(self.config.failure_penalty_s, False, time.perf_counter() - t0,
                          status, arrays)

    # -- internals -------------------------------------------------------------------------

    def _phase(self, phase: str, since: float) -> float:
        """Add the time since ``since`` to ``phase``; returns now."""
        now = time.perf_counter()
        self.phase_seconds[phase] += now - since
        return now

    @staticmethod
    def _model_key(scene: Scene) -> str:
        return f"{scene.key}:{hash(scene.boxes)}"

    def _remember(self, scene: Scene, model: SceneModel) -> None:
        self._models[self._model_key(scene)] = model
        self._models.move_to_end(self._model_key(scene))
        while len(self._models) > _MODEL_CACHE_SIZE:
            self._models.popitem(last=False)
