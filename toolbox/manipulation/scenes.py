"""Scene sampling: table, target, obstacle structures, start and goal configurations.

A scene is plain data (:class:`Scene`, it pickles): boxes, the start configuration and the goal
configuration (the IK solution for the pre-grasp pose over the target). Each scene derives from
its own ``numpy.random.SeedSequence``: the structure family first (once, so that rejections do
not tilt the mixture), then the layout; a layout that breaks a rejection rule (start in
collision, no collision-free IK solution for the pre-grasp pose) is replaced by the next draw
of the same stream, so scene ``i`` is the same whatever else was generated.

Structures are laid out in the target's frame: ``u`` points from the robot base to the target
(in the table plane), ``v`` is ``u`` turned +90° (the robot's left when it faces the target).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions

from toolbox.manipulation.obstacles import Box, Obstacle, ObstacleSet, obstacles_to_sdf
from toolbox.manipulation.config import (
    CabinetFamily,
    ClutterFamily,
    DoorWallFamily,
    ManipulationConfig,
    RadialWallFamily,
    WallEndFamily,
)
from toolbox.manipulation.features import clearance
from toolbox.manipulation.trajopt import SafetyNetFired, safety_net
from toolbox.manipulation.robot import ARM_URL, SceneModel, arm_kinematics, build_scene_model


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


class SceneRejected(Exception):
    """Internal: this draw breaks a rejection rule; draw again."""


# ---------------------------------------------------------------------------------------
# structure families


@dataclass(frozen=True)
class _Frame:
    """The target's planar frame: origin at the target, u away from the base, v to its left."""

    origin: np.ndarray  # (2,)
    u: np.ndarray
    v: np.ndarray
    yaw: float

    def box(self, name: str, along_u: float, along_v: float, size_u: float, size_v: float,
            z_low: float, z_high: float) -> Box:
        xy = self.origin + along_u * self.u + along_v * self.v
        return Box(
            name,
            (float(xy[0]), float(xy[1]), 0.5 * (z_low + z_high)),
            (float(size_u), float(size_v), float(z_high - z_low)),
            float(self.yaw),
        )


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _wall_pieces(frame: _Frame, name: str, distance: float, thickness: float, z0: float,
                 height: float, lateral_lo: float, lateral_hi: float) -> list[Box]:
    width = lateral_hi - lateral_lo
    if width <= 1e-3:
        return []
    return [frame.box(name, -distance, 0.5 * (lateral_lo + lateral_hi), thickness, width, z0,
                      z0 + height)]


def _door_wall(rng, fam: DoorWallFamily, frame: _Frame, z0: float) -> tuple[list[Box], dict]:
    distance = _uniform(rng, fam.distance_m)
    height = _uniform(rng, fam.height_m)
    width = _uniform(rng, fam.width_m)
    door_w = _uniform(rng, fam.door_width_m)
    door_h = _uniform(rng, fam.door_height_m)
    offset = _uniform(rng, fam.door_offset_m)
    lo, hi = offset - 0.5 * door_w, offset + 0.5 * door_w
    boxes = _wall_pieces(frame, "wall_right", distance, fam.thickness_m, z0, height, -width / 2, lo)
    boxes += _wall_pieces(frame, "wall_left", distance, fam.thickness_m, z0, height, hi, width / 2)
    if door_h < height - 1e-3:
        boxes.append(frame.box("lintel", -distance, offset, fam.thickness_m, door_w,
                               z0 + door_h, z0 + height))
    return boxes, {"distance_m": distance, "height_m": height, "door_offset_m": offset,
                   "door_width_m": door_w, "door_height_m": door_h}


def _wall_end(rng, fam: WallEndFamily, frame: _Frame, z0: float) -> tuple[list[Box], dict]:
    distance = _uniform(rng, fam.distance_m)
    height = _uniform(rng, fam.height_m)
    width = _uniform(rng, fam.width_m)
    end = _uniform(rng, fam.end_offset_m)
    side = 1.0 if rng.random() < 0.5 else -1.0  # +1: the way around is on the left (+v)
    # the wall covers the other side; its end stays ``end`` clear of the base→target line,
    # where the arm's goal posture crosses the wall's plane
    lo, hi = (-end - width, -end) if side > 0 else (end, end + width)
    boxes = _wall_pieces(frame, "wall", distance, fam.thickness_m, z0, height, lo, hi)
    return boxes, {"distance_m": distance, "height_m": height, "open_side": side,
                   "end_offset_m": end}


def _radial_wall(rng, fam: RadialWallFamily, target_azimuth: float, start_azimuth: float,
                 z0: float) -> tuple[list[Box], dict]:
    gap = math.atan2(math.sin(target_azimuth - start_azimuth),
                     math.cos(target_azimuth - start_azimuth))
    if abs(gap) < fam.min_separation_rad:
        raise SceneRejected("start and target too close in azimuth for a radial wall")
    phi = start_azimuth + _uniform(rng, fam.azimuth_fraction) * gap
    frame = _Frame(np.zeros(2), np.array([math.cos(phi), math.sin(phi)]),
                   np.array([-math.sin(phi), math.cos(phi)]), phi)
    height = _uniform(rng, fam.height_m)
    r_in, r_out = _uniform(rng, fam.inner_radius_m), _uniform(rng, fam.outer_radius_m)
    t = fam.thickness_m
    details = {"azimuth_rad": phi, "height_m": height, "inner_radius_m": r_in,
               "door_radius_m": 0.0}
    segments = [(r_in, r_out)]
    boxes: list[Box] = []
    if rng.random() < fam.door_probability:
        band = fam.door_radius_bands_m[int(rng.integers(len(fam.door_radius_bands_m)))]
        r_door = _uniform(rng, band)
        w = _uniform(rng, fam.door_width_m)
        h = _uniform(rng, fam.door_height_m)
        lo, hi = max(r_door - w / 2, r_in), min(r_door + w / 2, r_out)
        segments = [(r_in, lo), (hi, r_out)]
        if h < height - 1e-3:
            boxes.append(frame.box("lintel", 0.5 * (lo + hi), 0.0, hi - lo, t, z0 + h, z0 + height))
        details.update(door_radius_m=r_door, door_width_m=w, door_height_m=h)
    for i, (a, b) in enumerate(segments):
        if b - a > 1e-3:
            boxes.append(frame.box(f"wall_{i}", 0.5 * (a + b), 0.0, b - a, t, z0, z0 + height))
    return boxes, details


def _cabinet(rng, fam: CabinetFamily, frame: _Frame, z0: float) -> tuple[list[Box], dict]:
    w = _uniform(rng, fam.inner_width_m)
    d = _uniform(rng, fam.inner_depth_m)
    h = _uniform(rng, fam.inner_height_m)
    t = fam.thickness_m
    opening = fam.openings[int(rng.integers(len(fam.openings)))]
    boxes = [frame.box("roof", 0.0, 0.0, d + 2 * t, w + 2 * t, z0 + h, z0 + h + t)]
    boxes.append(frame.box("back", d / 2 + t / 2, 0.0, t, w + 2 * t, z0, z0 + h))
    if opening != "front":
        boxes.append(frame.box("front", -d / 2 - t / 2, 0.0, t, w + 2 * t, z0, z0 + h))
    if opening != "left":
        boxes.append(frame.box("side_left", 0.0, w / 2 + t / 2, d, t, z0, z0 + h))
    if opening != "right":
        boxes.append(frame.box("side_right", 0.0, -w / 2 - t / 2, d, t, z0, z0 + h))
    code = {"front": 0.0, "left": 1.0, "right": -1.0}[opening]
    return boxes, {"inner_width_m": w, "inner_depth_m": d, "inner_height_m": h, "opening": code}


def _clutter_boxes(rng, n: int, size_m, height_m, radius_m, frame: _Frame, z0: float,
                   target: Box, prefix: str) -> list[Box]:
    boxes: list[Box] = []
    keep_out = 0.5 * max(target.size_m[0], target.size_m[1]) + 0.04
    for i in range(n):
        for _ in range(20):
            r = _uniform(rng, radius_m)
            angle = float(rng.uniform(-math.pi, math.pi))
            sx, sy = _uniform(rng, size_m), _uniform(rng, size_m)
            along_u, along_v = r * math.cos(angle), r * math.sin(angle)
            # keep the box's footprint off the target
            if abs(along_u) - sx / 2 > keep_out or abs(along_v) - sy / 2 > keep_out:
                break
        else:
            continue
        h = _uniform(rng, height_m)
        boxes.append(frame.box(f"{prefix}{i}", along_u, along_v, sx, sy, z0, z0 + h))
    return boxes


def _structure(rng, config: ManipulationConfig, family, frame: _Frame, target: Box,
               z0: float, start_azimuth: float) -> tuple[list[Box], dict]:
    if isinstance(family, RadialWallFamily):
        boxes, details = _radial_wall(rng, family, frame.yaw, start_azimuth, z0)
    elif isinstance(family, DoorWallFamily):
        boxes, details = _door_wall(rng, family, frame, z0)
    elif isinstance(family, WallEndFamily):
        boxes, details = _wall_end(rng, family, frame, z0)
    elif isinstance(family, CabinetFamily):
        boxes, details = _cabinet(rng, family, frame, z0)
    elif isinstance(family, ClutterFamily):
        n = int(rng.integers(family.n_boxes[0], family.n_boxes[1] + 1))
        boxes = _clutter_boxes(rng, n, family.size_m, family.height_m, family.radius_m, frame,
                               z0, target, "clutter_")
        return boxes, {"n_boxes": float(len(boxes))}
    else:  # pragma: no cover - the union is closed
        raise ValueError(f"unknown obstacle family {family!r}")
    n = int(rng.integers(family.n_clutter[0], family.n_clutter[1] + 1))
    extra = config.obstacles.clutter
    boxes += _clutter_boxes(rng, n, extra.size_m, extra.height_m, extra.radius_m, frame, z0,
                            target, "clutter_")
    return boxes, details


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


def _table_and_target(rng, config: ManipulationConfig) -> tuple[Box, Box, float]:
    table_cfg, target_cfg = config.table, config.target
    sx, sy, sz = table_cfg.size_m
    z0 = table_cfg.top_z_m
    table = Box("table", (table_cfg.center_xy_m[0], table_cfg.center_xy_m[1], z0 - sz / 2),
                (sx, sy, sz), 0.0)
    tx, ty = _uniform(rng, target_cfg.x_range_m), _uniform(rng, target_cfg.y_range_m)
    size = target_cfg.size_m
    yaw = math.atan2(ty, tx)
    target = Box("target", (tx, ty, z0 + size[2] / 2), size, yaw)
    return table, target, z0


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
    last = "no attempt"
    # the family is drawn once, so that rejections do not tilt the mixture to easy families;
    # only when it cannot be placed in max_attempts draws is another family drawn (rare)
    for attempt in range(1, FAMILY_DRAWS * rules.max_attempts + 1):
        if (attempt - 1) % rules.max_attempts == 0:
            family = _choose_family(rng, config)
        table, target, z0 = _table_and_target(rng, config)
        xy = np.array(target.center_m[:2])
        u = xy / np.linalg.norm(xy)
        frame = _Frame(xy, u, np.array([-u[1], u[0]]), math.atan2(u[1], u[0]))
        q_start = np.array(config.start_q_rad, dtype=float)
        q_start[0] += _uniform(rng, config.start_yaw_range_rad)
        if config.start_noise_rad > 0:
            q_start = q_start + rng.normal(0.0, config.start_noise_rad, n_joints)
        q_start = np.clip(q_start, kin.q_lower, kin.q_upper)
        p_start = kin.tool_positions(q_start[None])[0]
        try:
            obstacles, details = _structure(rng, config, family, frame, target, z0,
                                            math.atan2(p_start[1], p_start[0]))
        except SceneRejected as why:
            last = str(why)
            continue
        boxes = (table, target, *obstacles)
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
