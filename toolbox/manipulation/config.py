"""Scenario section of the manipulation domain: the scene distribution, the seed library, the
local optimizer and how a result is judged.

Everything here is plain pydantic data (no Drake): a worker process receives it, builds its
own plant and reproduces every evaluation from it. Lengths are in metres, angles in radians,
times in seconds; the unit is part of each field name.

Scene structure families are mixed with weights (``obstacles.families``), each a variant chosen
by its ``kind``. Only structures that block the route over the top of the target make the
straight-line seed fail under a decent local optimizer (measured on ~50 scenes per family:
CHOMP lifts the arm over anything it can reach over), and the route that works should change
from scene to scene: a tall wall with a door
at a random lateral offset, a tall wall whose open end lies on a random side, a cabinet whose
roof closes the space above the target and whose opening faces a random side, and plain
clutter near the target (the easy scenes).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from toolbox.manipulation.evaluation_config import (CertificationConfig, FallbackConfig, FeatureConfig,
                                                   PostprocessConfig)
from toolbox.manipulation.fixed_obstacles import FixedObstacles, repeated_name, support_problem
from toolbox.manipulation.robot_config import RobotConfig
from toolbox.manipulation.scene_config import SceneSource
from toolbox.schema import ExistingFile, StrictModel, check_files


def _list_to_tuple(value: object) -> object:
    """YAML gives lists; the fields are tuples (hashable, frozen). Elements stay strict."""
    return tuple(value) if isinstance(value, list) else value


_Tuple = BeforeValidator(_list_to_tuple)
Range = Annotated[tuple[float, float], _Tuple]
IntRange = Annotated[tuple[int, int], _Tuple]
Vec2 = Annotated[tuple[float, float], _Tuple]
Vec3 = Annotated[tuple[float, float, float], _Tuple]
Joints = Annotated[tuple[float, ...], _Tuple]
Opening = Literal["front", "left", "right"]

#: Start posture of the arm: hand retracted above the near edge of the table, gripper down.
DEFAULT_START_Q = (0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0)


def _check_range(name: str, value: tuple[float, float]) -> None:
    if value[0] > value[1]:
        raise ValueError(f"{name} must be (low, high) with low <= high; got {value}")


class RangeModel(StrictModel):
    """Base of sections holding ``(low, high)`` pairs: checks every such pair is ordered."""

    @model_validator(mode="after")
    def _ranges_ordered(self) -> RangeModel:
        for name, value in self:
            if isinstance(value, tuple) and len(value) == 2 and all(
                isinstance(v, (int, float)) for v in value
            ):
                _check_range(name, value)
        return self


class TableConfig(StrictModel):
    """The table in front of the robot; its top surface is at ``top_z_m``."""

    size_m: Vec3 = Field(default=(0.9, 1.4, 0.05), description="Size (x, y, z) of the table box in metres; z is the thickness of its top.")
    center_xy_m: Vec2 = Field(default=(0.72, 0.0), description="Centre of the table in the world x-y plane (robot base at the origin), in metres.")
    top_z_m: float = Field(default=0.0, description="Height of the table's top surface in the world frame, in metres; the target and obstacles stand on it.")
    add_box: bool = Field(default=True, description="Add the table box to every scene; false when obstacles.fixed holds your own table (the target then stands at top_z_m on it).")


class TargetConfig(RangeModel):
    """The object to grasp: a box placed uniformly in a region of the table top."""

    size_m: Vec3 = Field(default=(0.05, 0.05, 0.12), description="Size (x, y, z) of the target box in metres; it stands on the table, turned to face the robot base.")
    x_range_m: Range = Field(default=(0.58, 0.75), description="Range (low, high) of the target centre's world x, drawn uniformly, in metres.")
    y_range_m: Range = Field(default=(-0.3, 0.3), description="Range (low, high) of the target centre's world y, drawn uniformly, in metres.")


class DoorWallFamily(RangeModel):
    """A tall wall between the robot and the target with a door at a random lateral offset.

    The wall is perpendicular to the base→target direction, ``distance_m`` in front of the
    target (towards the robot). When the door is lower than the wall a lintel closes the wall
    above it, so the way to the target is through the door (or around a wall end, if reachable).
    """

    kind: Literal["door_wall"] = "door_wall"
    weight: float = Field(default=1.0, ge=0.0, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn).")
    distance_m: Range = Field(default=(0.12, 0.20), description="Range of the wall's distance in front of the target, towards the robot, in metres.")
    height_m: Range = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres.")
    width_m: Range = Field(default=(1.0, 1.3), description="Range of the wall's total width, centred on the base-target line, in metres.")
    thickness_m: float = Field(default=0.05, gt=0.0, description="Thickness of the wall and lintel boxes, in metres.")
    door_width_m: Range = Field(default=(0.30, 0.40), description="Range of the door's width, in metres.")
    door_height_m: Range = Field(default=(0.8, 1.5), description="Range of the door's height above the table top, in metres; a lintel closes the wall above a lower door.")
    door_offset_m: Range = Field(default=(-0.3, 0.3), description="Range of the door centre's lateral offset from the base-target line, in metres.")
    n_clutter: IntRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target.")


class WallEndFamily(RangeModel):
    """A tall wall between the robot and the target on one (random) side of the base→target
    line; its end stays ``end_offset_m`` clear of that line, where the goal posture crosses."""

    kind: Literal["wall_end"] = "wall_end"
    weight: float = Field(default=1.0, ge=0.0, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn).")
    distance_m: Range = Field(default=(0.12, 0.20), description="Range of the wall's distance in front of the target, towards the robot, in metres.")
    height_m: Range = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres.")
    width_m: Range = Field(default=(0.7, 1.0), description="Range of the wall's width, from its end outwards on its side of the base-target line, in metres.")
    thickness_m: float = Field(default=0.05, gt=0.0, description="Thickness of the wall box, in metres.")
    end_offset_m: Range = Field(default=(0.10, 0.20), description="Range of the gap between the wall's end and the base-target line, in metres.")
    n_clutter: IntRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target.")


class RadialWallFamily(RangeModel):
    """A tall wall running away from the robot base between the start hand and the target.

    The arm has to swing joint 1 across it: over the top is closed (``height_m``), the far end
    lies beyond reach, so the ways across are a door (drawn with ``door_probability``) near
    the base or far out, and the gap near the base (``inner_radius_m``). Needs a start yaw that
    differs from the target's azimuth (``start_yaw_range_rad``); scenes whose start hand and
    target are closer than ``min_separation_rad`` in azimuth are redrawn.
    """

    kind: Literal["radial_wall"] = "radial_wall"
    weight: float = Field(default=1.0, ge=0.0, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn).")
    height_m: Range = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres.")
    outer_radius_m: Range = Field(default=(1.0, 1.15), description="Range of the distance of the wall's far end from the robot base, in metres.")
    thickness_m: float = Field(default=0.05, gt=0.0, description="Thickness of the wall and lintel boxes, in metres.")
    inner_radius_m: Range = Field(default=(0.15, 0.30), description="Range of the distance of the wall's near end from the robot base (the gap near the base), in metres.")
    door_probability: float = Field(default=1.0, ge=0.0, le=1.0, description="Probability that the wall gets a door (0 = never, 1 = always).")
    door_radius_bands_m: Annotated[tuple[Range, ...], _Tuple] = ((0.45, 0.75),)
    """The door's radius is drawn from one of these bands, chosen uniformly."""
    door_width_m: Range = Field(default=(0.28, 0.40), description="Range of the door's width along the wall, in metres.")
    door_height_m: Range = Field(default=(0.6, 1.5), description="Range of the door's height above the table top, in metres; a lintel closes the wall above a lower door.")
    azimuth_fraction: Range = (0.45, 0.55)
    """Where the wall stands between the start hand's azimuth (0) and the target's (1)."""
    min_separation_rad: float = Field(default=0.45, ge=0.0, description="Smallest azimuth gap between start hand and target, in radians; scenes with a smaller gap are redrawn.")
    n_clutter: IntRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target.")


class CabinetFamily(RangeModel):
    """A cabinet around the target: a roof that closes the space above it, walls on three
    sides and an opening on a side drawn from ``openings``."""

    kind: Literal["cabinet"] = "cabinet"
    weight: float = Field(default=1.0, ge=0.0, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn).")
    inner_width_m: Range = Field(default=(0.40, 0.55), description="Range of the cabinet's inner width, across the base-target line, in metres.")
    inner_depth_m: Range = Field(default=(0.40, 0.55), description="Range of the cabinet's inner depth, along the base-target line, in metres.")
    inner_height_m: Range = Field(default=(0.60, 0.75), description="Range of the inner height from the table top to the underside of the roof, in metres.")
    thickness_m: float = Field(default=0.04, gt=0.0, description="Thickness of the roof and wall boxes, in metres.")
    openings: Annotated[tuple[Opening, ...], _Tuple] = ("front",)
    """Side or sides the opening may face (drawn uniformly). With a front wall the goal posture
    has to enter from the side, which the pre-grasp IK rarely finds: such draws are mostly
    rejected and cost sampling time."""
    n_clutter: IntRange = Field(default=(0, 1), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target.")


class ClutterFamily(RangeModel):
    """Random boxes on the table near the target (the easy scenes)."""

    kind: Literal["clutter"] = "clutter"
    weight: float = Field(default=1.0, ge=0.0, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn).")
    n_boxes: IntRange = Field(default=(3, 8), description="Range (low, high, inclusive) of boxes placed; a box not kept off the target in 20 tries is skipped.")
    size_m: Range = Field(default=(0.05, 0.30), description="Range of each box's side lengths (x and y drawn separately), in metres.")
    height_m: Range = Field(default=(0.05, 0.45), description="Range of each box's height above the table top, in metres.")
    radius_m: Range = Field(default=(0.12, 0.40), description="Range of the distance of each box centre from the target centre, in metres.")


Family = Annotated[
    DoorWallFamily | WallEndFamily | RadialWallFamily | CabinetFamily | ClutterFamily,
    Field(discriminator="kind"),
]


class ClutterBoxes(RangeModel):
    """Size of the extra clutter boxes that a structure family may add near the target."""

    size_m: Range = Field(default=(0.05, 0.15), description="Range of each box's side lengths (x and y drawn separately), in metres.")
    height_m: Range = Field(default=(0.05, 0.25), description="Range of each box's height above the table top, in metres.")
    radius_m: Range = Field(default=(0.12, 0.30), description="Range of the distance of each box centre from the target centre, in metres.")


class ObstacleConfig(StrictModel):
    """Obstacle structure families, mixed with their weights."""

    families: Annotated[tuple[Family, ...], _Tuple] = Field(default=(
        RadialWallFamily(weight=0.75),
        CabinetFamily(weight=0.12),
        DoorWallFamily(weight=0.05),
        WallEndFamily(weight=0.04),
        ClutterFamily(weight=0.04),
    ), description="Structure families, each chosen by its kind; a scene draws one with probability proportional to its weight.")
    clutter: ClutterBoxes = Field(default=ClutterBoxes(), description="Size of the extra clutter boxes that the families add (their n_clutter).")
    fixed: FixedObstacles = Field(default=(), description="Obstacles added to every scene as written (a shape of box, cylinder, sphere or mesh each), e.g. your own table, a shelf, a wall.")

    @model_validator(mode="after")
    def _some_weight(self) -> ObstacleConfig:
        if not self.families or sum(f.weight for f in self.families) <= 0.0:
            raise ValueError("obstacles.families needs at least one family with weight > 0")
        if (name := repeated_name(self.fixed)) is not None:
            raise ValueError(f"fixed: the name {name!r} is given twice; names must be unique")
        return self


class RejectionConfig(StrictModel):
    """Rules a sampled scene must pass; a scene that fails is resampled from the next draw of
    its own random stream."""

    max_attempts: int = Field(default=60, ge=1, description="Scene draws per drawn family; after 5 families' worth of failed draws sampling stops with an error.")
    ik_restarts: int = Field(default=3, ge=1, description="Initial guesses of the pre-grasp IK: the nominal posture plus ik_restarts - 1 random perturbations.")
    ik_max_iterations: int = Field(default=100, ge=1)
    """SNOPT major iterations of the pre-grasp IK: the limit meant to bind, so that a scene
    does not depend on the machine's load; the time limit is only a safety net."""
    ik_time_limit_s: float = Field(default=1.0, gt=0.0)
    """Wall-clock safety net of one IK solve (2–4 ms on one core of a 2-core machine); a warning is logged if it fires."""
    ik_position_tolerance_m: float = Field(default=0.002, gt=0.0, description="Allowed deviation of the tool point from the pre-grasp position, per axis, in metres.")
    ik_angle_tolerance_rad: float = Field(default=0.05, ge=0.0, description="Largest angle between the gripper axis and straight down at the pre-grasp pose, in radians.")
    ik_min_distance_m: float = Field(default=0.01, ge=0.0, description="Clearance the pre-grasp IK keeps from collisions, in metres; 0 turns the constraint off.")
    start_clearance_m: float = Field(default=0.02, ge=0.0, description="Smallest clearance of the start posture from the scene's boxes, in metres; a closer start is redrawn.")


class SeedLibraryConfig(StrictModel):
    """The library: ``n_left + n_right`` seeds start → left/right posture → exploration point →
    goal, then ``n_direct`` seeds start → exploration point → goal. The exploration offsets are
    drawn once from ``library_seed`` and fixed per seed index."""

    n_left: int = Field(default=15, ge=0, description="Seeds that pass through the left-arm posture (the first seed indices).")
    n_right: int = Field(default=15, ge=0, description="Seeds that pass through the right-arm posture (after the left ones).")
    n_direct: int = Field(default=0, ge=0, description="Seeds with no posture waypoint: start, exploration point, goal (after the right ones).")
    left_posture_rad: Joints | None = Field(default=None, description="The left-arm posture waypoint (planned joints); None = the shipped iiwa14's when neither posture is named, else one computed for the robot (elbow to the left of the shoulder-wrist plane, near start_q_rad, or mid-range when start_q_rad is the iiwa14's default and the robot is not).")
    right_posture_rad: Joints | None = Field(default=None, description="The right-arm posture waypoint; None = the shipped iiwa14's (the left one mirrored) when neither posture is named, else one computed for the robot (elbow to the right).")
    library_file: ExistingFile | None = Field(default=None, description="A seed library learned from data (python -m toolbox.manipulation.data_library): its seeds data_00... follow the others.")
    turn_postures_with_start: bool = Field(default=True, description="Turn both postures with the start's first joint, so the prefix stays short whatever the start's yaw.")
    perturbation_scale_rad: float = Field(default=0.6, ge=0.0, description="Standard deviation, per joint, of the fixed exploration offsets, in radians.")
    library_seed: int = Field(default=20120613, ge=0, description="Random seed of the exploration offsets, so seed i means the same in every scene.")
    n_waypoints: int = Field(default=32, ge=4, description="Waypoints of every seed and of the straight line, spaced evenly along the path.")
    goal_approach_m: float = Field(default=0.0, ge=0.0, le=1.0, description="Bend every library seed so that its last edge backs the tool out of the goal by this distance along goal_approach_axis, orientation held (a goal inside a shelf or a box is entered along the tool's axis; needs 6 or more planned joints); 0 = seeds as built. The straight line is never bent.")
    goal_approach_axis: Vec3 = Field(default=(0.0, 0.0, 1.0), description="The tool frame's axis along which the tool enters the goal (goal_approach_m).")

    @model_validator(mode="after")
    def _some_seed(self) -> SeedLibraryConfig:
        if self.n_left + self.n_right + self.n_direct < 1 and self.library_file is None:
            raise ValueError("seeds: n_left + n_right + n_direct must be >= 1, or name a library_file")
        return self

    @field_validator("library_file")
    @classmethod
    def _library_readable(cls, path: str | None, info: ValidationInfo) -> str | None:
        """As a scenario file loads: a regular file of bounded size holding a library's JSON
        (its joints are checked against the robot's when the domain is built)."""
        if path is not None and check_files(info):
            from toolbox.manipulation.data_library import read_library

            read_library(path)
        return path

    @field_validator("goal_approach_axis")
    @classmethod
    def _nonzero_axis(cls, axis: tuple[float, float, float]) -> tuple[float, float, float]:
        if not any(axis):
            raise ValueError("the axis must not be the zero vector")
        return axis


class ChompConfig(StrictModel):
    """Numpy CHOMP: covariant gradient descent, finite-difference smoothness metric, obstacle
    cost on link spheres against analytic box distances. The default optimizer: measured in
    ``benchmarks/seed_evaluation.py`` at ~30-50x the seeds/s of ``kinematic_trajopt``.

    Measured on the quickstart scenes: 91% of the runs that end collision-free are clear of obstacles within 10
    iterations and 96% within 20 (60 allowed); more iterations barely change which seeds
    succeed, they only make failing runs slower.
    """

    kind: Literal["chomp"] = "chomp"
    max_iterations: int = Field(default=20, ge=1, description="Largest number of CHOMP iterations per seed.")
    time_limit_s: float = Field(default=10.0, gt=0.0)
    """A wall-clock safety net only (20 iterations take 20–60 ms on one core of a 2-core machine): the iteration budget
    binds; when the net fires the status says so (results then depend on load)."""
    step_size: float = Field(default=0.05, gt=0.0)
    """Scale of the covariant step A⁻¹∇ (A⁻¹ unnormalized)."""
    smoothness_weight: float = Field(default=0.05, ge=0.0, description="Weight of the smoothness term in CHOMP's gradient.")
    obstacle_weight: float = Field(default=1.0, ge=0.0, description="Weight of the obstacle-cost term in CHOMP's gradient.")
    epsilon_m: float = Field(default=0.06, gt=0.0)
    """Clearance below which a sphere pays obstacle cost (CHOMP's ε)."""
    max_step_rad: float = Field(default=0.12, gt=0.0)
    """Largest change of any waypoint in one iteration."""
    edge_samples: int = Field(default=0, ge=0, le=16)
    """Configurations sampled inside every edge whose obstacle gradient is spread onto the
    edge's two waypoints by their interpolation weights: CHOMP then sees an edge that cuts
    through a thin obstacle between two clear waypoints (a shelf board, a cage bar). 0: the
    waypoints only (each sample adds about one waypoint's cost per iteration)."""
    self_collision_weight: float = Field(default=0.0, ge=0.0)
    """Weight of a self-collision term that keeps pairs of the arm's spheres apart by
    ``self_collision_epsilon_m`` (pairs on different links whose bodies the checker does not
    filter and that never overlap at sampled self-collision-free configurations, the base's
    spheres included; :mod:`toolbox.manipulation.self_collision`); with it, early stopping also
    needs every pair ``early_stop_clearance_m`` apart. 0: no self-collision term."""
    self_collision_epsilon_m: float = Field(default=0.02, gt=0.0)
    """Distance below which a sphere pair pays self-collision cost (the term's ε)."""
    early_stop: bool = True
    """Stop once every sphere clears every obstacle (and, with the self-collision term, every
    pair of spheres the other) by ``early_stop_clearance_m`` at the waypoints,
    at the edge samples (``edge_samples``) and at the edge midpoints (CHOMP's own model; the
    certificate still decides success)."""
    early_stop_clearance_m: float = Field(default=0.015, ge=0.0, description="Clearance every sphere must keep from every box for early_stop to end a run, in metres.")
    early_stop_ends: bool = False
    """Let the fixed ends lower the clearance early stopping asks for: to at most the smaller
    of the start's and the goal's own clearance (CHOMP's model, obstacles and pairs) less half
    its size. Without it a run whose goal sits closer than ``early_stop_clearance_m`` to an
    obstacle can never stop early: it spends its whole budget however clear it already is."""
    stall_iterations: int = Field(default=0, ge=0)
    """Stop a run once its obstacle cost (the self-collision term's included, over the
    waypoints and the edge samples) has not fallen below ``1 − stall_improvement`` times the
    cost it had when it last did, for this many iterations: a run stuck in a local minimum then
    stops instead of spending its whole budget (a run already at zero cost that early stopping
    did not end stops too; the certificate still decides success). 0: never."""
    stall_improvement: float = Field(default=0.01, gt=0.0, lt=1.0)
    """The relative fall of the obstacle cost that counts as progress for ``stall_iterations``."""


class KinematicTrajoptConfig(StrictModel):
    """Drake ``KinematicTrajectoryOptimization`` solved by SNOPT, always with limits."""

    kind: Literal["kinematic_trajopt"] = "kinematic_trajopt"
    max_iterations: int = Field(default=100, ge=1)
    """SNOPT major iterations: the limit that bounds the time (200 let single solves run to
    ~6 s on one core of a 2-core machine)."""
    max_minor_iterations: int = Field(default=2000, ge=1)
    """SNOPT minor iterations (all major iterations together)."""
    time_limit_s: float = Field(default=30.0, gt=0.0)
    """A wall-clock safety net only: the iteration limits bind; when it fires the status says
    so (results then depend on the machine's load)."""
    num_control_points: int = Field(default=10, ge=4, description="Control points of the optimized B-spline trajectory.")
    spline_order: int = Field(default=4, ge=2, description="Order of the B-spline (4 = cubic).")
    num_collision_samples: int = Field(default=25, ge=2, description="Evenly spaced interior path points where the minimum-distance constraint is imposed.")
    min_distance_m: float = Field(default=0.03, ge=0.0, description="Minimum distance between bodies required at the collision samples, in metres.")
    influence_distance_m: float = Field(default=0.08, gt=0.0, description="Distance below which body pairs enter the minimum-distance constraint, in metres (above min_distance_m).")
    max_velocity_rad_s: float = Field(default=1.0, gt=0.0, description="Joint velocity bound, in rad/s; it also sets the initial duration guess.")
    duration_range_s: Range = Field(default=(0.5, 30.0), description="Allowed (low, high) trajectory duration, in seconds; the initial guess is clipped to it.")


Optimizer = Annotated[ChompConfig | KinematicTrajoptConfig, Field(discriminator="kind")]


class ManipulationConfig(RangeModel):
    """The manipulation domain: 7-DOF arm reaching a pre-grasp pose over a target on a table."""

    kind: Literal["manipulation"] = "manipulation"
    robot: RobotConfig = Field(default=RobotConfig(), description="The arm: model file, base, planned joints, tool frame (default: the shipped 7-DOF iiwa14).")
    scenes: SceneSource | None = Field(default=None, description="Scenes from files (kind moveit_problems: MotionBenchMaker's format; kind scene_files: SDFormat or model-directive files); None = the procedural scenes of table, target and obstacles.")
    table: TableConfig = Field(default=TableConfig(), description="The table the target and obstacles stand on.")
    target: TargetConfig = Field(default=TargetConfig(), description="The target box and the region of the table it is drawn from.")
    obstacles: ObstacleConfig = Field(default=ObstacleConfig(), description="Obstacle structure families and the extra clutter they add.")
    start_q_rad: Joints = Field(default=DEFAULT_START_Q, description="Start positions of the planned joints (rad or m), before the start yaw and noise are applied.")
    start_yaw_range_rad: Range = (-1.0, 1.0)
    """Joint 1 of the start is drawn from this range (added to ``start_q_rad[0]``)."""
    start_noise_rad: float = Field(default=0.0, ge=0.0, description="Standard deviation of Gaussian noise added to every start joint, in radians; 0 = none.")
    pregrasp_offset_m: float = Field(default=0.10, ge=0.0, description="Height of the pre-grasp tool point above the target's top, in metres.")
    rejection: RejectionConfig = Field(default=RejectionConfig(), description="Rules a sampled scene must pass, with the pre-grasp IK settings.")
    seeds: SeedLibraryConfig = Field(default=SeedLibraryConfig(), description="The seed library: the actions the methods put in order.")
    optimizer: Optimizer = Field(default=ChompConfig(), description="Local optimizer run from every seed, chosen by its kind (chomp or kinematic_trajopt).")
    features: FeatureConfig = Field(default=FeatureConfig(), description="Features beyond the paper's 17 per seed.")
    dense_check_step_rad: float = Field(default=0.02, gt=0.0)
    """Edge step of the checker's sampled edge check (``collision.dense_check``): a quick
    test only; success is decided by ``certification``."""
    certification: CertificationConfig = Field(default=CertificationConfig(), description="How a trajectory's success is proven.")
    postprocess: PostprocessConfig = Field(default=PostprocessConfig(), description="Shortcuts and TOPPRA timing of every certified trajectory.")
    failure_penalty_s: float = Field(default=40.0, ge=0.0, description="Cost of an action that fails, in seconds of the execution-time proxy.")
    fallback: FallbackConfig = Field(default=FallbackConfig(), description="The complete planner behind the list (reference action rrt_connect).")
    max_speed_rad_s: float = Field(default=1.0, gt=0.0)
    """Joint speed of the paper's execution-time proxy (the cost)."""

    @model_validator(mode="after")
    def _target_supported(self) -> ManipulationConfig:
        if (problem := support_problem(self)) is not None:
            raise ValueError(f"table.top_z_m: {problem}")
        return self
