"""Scene sampling: table, target, obstacle structures, start and goal configurations.

A scene is plain data (:class:`Scene`, it pickles): boxes, the start configuration and the goal
configuration (the IK solution for the pre-grasp pose over the target). Each scene derives from
its own ``numpy.random.SeedSequence``: the structure family first (once, so that rejections do
not tilt the mixture), then the layout; a layout that breaks a rejection rule (start in
collision, no collision-free IK solution for the pre-grasp pose) is replaced by the next draw
of the same stream, so scene ``i`` is the same whatever else was generated.

The structures are laid out in :mod:`toolbox.manipulation.scene.families`. The fixed obstacles of
``obstacles.fixed`` join every scene as written (after the table and the target, before the
structure); a draw whose target overlaps one of them is rejected. With ``table.add_box``
false no table box is added: the target stands at ``table.top_z_m`` on the user's own table.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions

from toolbox.manipulation.scene.families import Frame, SceneRejected, structure, uniform
from toolbox.manipulation.scene.obstacles import Box, Obstacle, ObstacleSet, obstacles_to_sdf, signed_distance
from toolbox.manipulation.scene.clearance import clearance
from toolbox.manipulation.robot.safety_net import SafetyNetFired, safety_net
from toolbox.manipulation.robot.plant import ARM_URL, SceneModel, build_scene_model
from toolbox.manipulation.robot.chain import arm_kinematics
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only
    from toolbox.manipulation.config import ManipulationConfig


@dataclass(frozen=True, eq=False)
class Scene:
    """One environment of the manipulation domain (plain data; it pickles)."""

    split: str
    index: int
    family: str
    boxes: tuple[Obstacle, ...]  # table, target and obstacles (boxes, cylinders, spheres)
    target: Box | None  # None in scenes from problem files (their goal is a configuration)
    q_start: np.ndarray = field(repr=False)
    q_goal: np.ndarray = field(repr=False)
    p_pregrasp_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attempts: int = 1
    details: tuple[tuple[str, float], ...] = ()
    robot_model: str = ARM_URL  # the robot's model reference, for the exported scene's note

    @property
    def key(self) -> str:
        return f"{self.split}/{self.index}"

    def goal_point(self) -> np.ndarray:
        """Where the task is: the target's centre, else the tool point at the goal."""
        return np.array(self.target.center_m if self.target is not None else self.p_pregrasp_m)

    def obstacle_set(self) -> ObstacleSet:
        """The obstacles stacked for vectorized distances (built once per scene)."""
        return self._obstacle_set

    @functools.cached_property
    def _obstacle_set(self) -> ObstacleSet:
        return ObstacleSet.from_obstacles(self.boxes)

    def to_sdf(self) -> str:
        """Drake-loadable SDFormat of the scene's obstacles (the arm is a separate file)."""
        note = (
            f"toolbox manipulation scene {self.key} ({self.family}); robot: {self.robot_model} welded "
            f"at the world origin; q_start={np.round(self.q_start, 6).tolist()} "
            f"q_goal={np.round(self.q_goal, 6).tolist()}"
        )
        return obstacles_to_sdf(self.boxes, model_name=f"scene_{self.split}_{self.index}", note=note)

    def as_dict(self) -> dict:
        return {
            "split": self.split,
            "index": self.index,
            "family": self.family,
            "boxes": [b.as_dict() for b in self.boxes],
            "q_start": self.q_start.tolist(),
            "q_goal": self.q_goal.tolist(),
            "p_pregrasp_m": list(self.p_pregrasp_m),
            "attempts": self.attempts,
            "details": dict(self.details),
        }


# ---------------------------------------------------------------------------------------
# rejection rules


def solve_pregrasp_ik(
    model: SceneModel,
    p_WT: np.ndarray,
    q_nominal: np.ndarray,
    guesses: list[np.ndarray],
    config: ManipulationConfig,
) -> tuple[np.ndarray | None, str]:
    """IK for the tool centre point at ``p_WT`` with the approach axis pointing down.

    Returns the first solution (over ``guesses``) that the collision checker confirms free.
    """
    rules = config.rejection
    plant, context = model.plant, model.plant_context
    tool = model.tool_frame()
    status = "no guesses"
    for guess in guesses:
        ik = InverseKinematics(plant, context, with_joint_limits=True)
        q = ik.q()
        tol = rules.ik_position_tolerance_m
        ik.AddPositionConstraint(tool, np.zeros(3), plant.world_frame(), p_WT - tol,
                                 p_WT + tol).evaluator().set_description("pregrasp position")
        ik.AddAngleBetweenVectorsConstraint(
            tool, np.array([0.0, 0.0, 1.0]), plant.world_frame(), np.array([0.0, 0.0, -1.0]),
            0.0, rules.ik_angle_tolerance_rad,
        ).evaluator().set_description("gripper axis down")
        if rules.ik_min_distance_m > 0:
            ik.AddMinimumDistanceLowerBoundConstraint(
                rules.ik_min_distance_m, 0.05
            ).evaluator().set_description("ik clearance")
        prog = ik.get_mutable_prog()
        prog.AddQuadraticErrorCost(np.eye(len(q_nominal)), q_nominal, q)
        options = SolverOptions()
        options.SetOption(SnoptSolver.id(), "Major iterations limit", rules.ik_max_iterations)
        try:
            with safety_net(prog, rules.ik_time_limit_s):
                result = SnoptSolver().Solve(prog, guess, options)
        except SafetyNetFired as fired:
            logging.getLogger(__name__).warning("pre-grasp IK: %s", fired)
            status = f"ik stopped: {fired}"
            continue
        if not result.is_success():
            status = f"ik failed: {result.get_solution_result().name}"
            continue
        q_sol = result.GetSolution(q)
        if not model.checker.CheckConfigCollisionFree(q_sol):
            status = "ik solution in collision"
            continue
        return q_sol, "ok"
    return None, status


def _choose_family(rng, config: ManipulationConfig):
    families = config.obstacles.families
    weights = np.array([f.weight for f in families], dtype=float)
    return families[int(rng.choice(len(families), p=weights / weights.sum()))]


def _table_and_target(rng, config: ManipulationConfig) -> tuple[tuple[Box, ...], Box, float]:
    """The table (none when ``table.add_box`` is false), the target and the table top's z."""
    table_cfg, target_cfg = config.table, config.target
    sx, sy, sz = table_cfg.size_m
    z0 = table_cfg.top_z_m
    table = (Box("table", (table_cfg.center_xy_m[0], table_cfg.center_xy_m[1], z0 - sz / 2),
                 (sx, sy, sz), 0.0),) if table_cfg.add_box else ()
    tx, ty = uniform(rng, target_cfg.x_range_m), uniform(rng, target_cfg.y_range_m)
    size = target_cfg.size_m
    yaw = math.atan2(ty, tx)
    target = Box("target", (tx, ty, z0 + size[2] / 2), size, yaw)
    return table, target, z0


def _overlaps(box: Box, obstacles: ObstacleSet, inset_m: float = 2e-3) -> bool:
    """Whether any of ``obstacles`` reaches into ``box`` (a grid of points ``inset_m`` inside
    its faces, so that the surface it stands on does not count)."""
    half = [max(s / 2 - inset_m, 0.0) for s in box.size_m]
    grid = np.stack(np.meshgrid(*(np.linspace(-h, h, 5) for h in half)), -1).reshape(-1, 3)
    points = grid @ box.rotation().T + np.asarray(box.center_m)
    return bool((signed_distance(points, obstacles)[0] < 0.0).any())


FAMILY_DRAWS = 5
"""Families tried, max_attempts draws each, before a scene is declared impossible."""


def sample_scene(
    config: ManipulationConfig, split: str, index: int, seed: np.random.SeedSequence
) -> tuple[Scene, SceneModel]:
    """Sample scene ``index`` of ``split`` from its own seed; returns it with its Drake model."""
    rng = np.random.default_rng(seed)
    kin = arm_kinematics(config.robot)
    n_joints = kin.n_joints
    rules = config.rejection
    fixed = tuple(spec.obstacle() for spec in config.obstacles.fixed)
    fixed_set = ObstacleSet.from_obstacles(fixed) if fixed else None
    last = "no attempt"
    # the family is drawn once, so that rejections do not tilt the mixture to easy families;
    # only when it cannot be placed in max_attempts draws is another family drawn (rare)
    for attempt in range(1, FAMILY_DRAWS * rules.max_attempts + 1):
        if (attempt - 1) % rules.max_attempts == 0:
            family = _choose_family(rng, config)
        table, target, z0 = _table_and_target(rng, config)
        xy = np.array(target.center_m[:2])
        u = xy / np.linalg.norm(xy)
        frame = Frame(xy, u, np.array([-u[1], u[0]]), math.atan2(u[1], u[0]))
        q_start = np.array(config.start_q_rad, dtype=float)
        q_start[0] += uniform(rng, config.start_yaw_range_rad)
        if config.start_noise_rad > 0:
            q_start = q_start + rng.normal(0.0, config.start_noise_rad, n_joints)
        q_start = np.clip(q_start, kin.q_lower, kin.q_upper)
        p_start = kin.tool_positions(q_start[None])[0]
        try:
            obstacles, details = structure(rng, config, family, frame, target, z0,
                                            math.atan2(p_start[1], p_start[0]))
        except SceneRejected as why:
            last = str(why)
            continue
        if fixed_set is not None and _overlaps(target, fixed_set):
            last = "target overlaps a fixed obstacle"
            continue
        boxes = (*table, target, *fixed, *obstacles)
        box_set = ObstacleSet.from_obstacles(boxes)
        if clearance(kin, q_start, box_set)[0] < rules.start_clearance_m:
            last = "start in collision"
            continue
        p_WT = np.array([xy[0], xy[1], z0 + target.size_m[2] + config.pregrasp_offset_m])
        scene_stub = Scene(split, index, family.kind, boxes, target, q_start, q_start)
        model = build_scene_model(scene_stub.to_sdf(), config.dense_check_step_rad, config.robot)
        if not model.checker.CheckConfigCollisionFree(q_start):
            last = "start in collision (checker)"
            continue
        q_nominal = q_start.copy()
        q_nominal[0] = math.atan2(xy[1], xy[0])
        guesses = [q_nominal] + [
            np.clip(q_nominal + rng.normal(0.0, 0.5, n_joints), kin.q_lower, kin.q_upper)
            for _ in range(rules.ik_restarts - 1)
        ]
        q_goal, last = solve_pregrasp_ik(model, p_WT, q_nominal, guesses, config)
        if q_goal is None:
            continue
        scene = Scene(
            split=split,
            index=index,
            family=family.kind,
            boxes=boxes,
            target=target,
            q_start=q_start,
            q_goal=q_goal,
            p_pregrasp_m=tuple(float(x) for x in p_WT),
            attempts=attempt,
            details=tuple(sorted((k, float(v)) for k, v in details.items())),
            robot_model=config.robot.model,
        )
        return scene, model
    raise ValueError(
        f"no valid scene for {split}/{index} in {FAMILY_DRAWS * rules.max_attempts} attempts "
        f"(last rejection: {last}); widen the target region or relax rejection"
    )
