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
clutter near the target (the easy scenes). Their models live in
:mod:`toolbox.manipulation.family_config`, the bounds of every value in
:mod:`toolbox.manipulation.bounds`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from toolbox.manipulation.bounds import (MAX_ITERATIONS, MAX_OPTIMIZER_WORK, MAX_SCENE_M,
                                         MAX_SEEDS, MAX_TIME_S, MAX_WAYPOINTS, AngleRange, AsTuple,
                                         Coordinate, CoordinateRange, Joints, Length, Size3, Vec2,
                                         Vec3)
from toolbox.manipulation.evaluation_config import (CertificationConfig, FallbackConfig, FeatureConfig,
                                                   PostprocessConfig)
from toolbox.manipulation.family_config import (CabinetFamily, ClutterBoxes, ClutterFamily,
                                                DoorWallFamily, Family, RadialWallFamily,
                                                RangeModel, WallEndFamily)
from toolbox.manipulation.fixed_obstacles import FixedObstacles, repeated_name, support_problem
from toolbox.manipulation.robot_config import RobotConfig
from toolbox.manipulation.scene_config import SceneSource
from toolbox.schema import ExistingFile, StrictModel, check_files
from toolbox.manipulation.scene_config import SceneFiles
from toolbox.workload import Workload

Duration = Annotated[float, Field(gt=0.0, le=86_400.0)]

#: Start posture of the arm: hand retracted above the near edge of the table, gripper down.
DEFAULT_START_Q = (0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0)


class TableConfig(StrictModel):
    """The table in front of the robot; its top surface is at ``top_z_m``."""

    size_m: Size3 = Field(default=(0.9, 1.4, 0.05), description="Size (x, y, z) of the table box in metres; z is the thickness of its top. Each positive (Drake refuses a box of size 0) and at most 1000 m (MAX_SCENE_M: the arm reaches about 1 m).")
    center_xy_m: Vec2 = Field(default=(0.72, 0.0), description="Centre of the table in the world x-y plane (robot base at the origin), in metres; within ±1000 m.")
    top_z_m: Coordinate = Field(default=0.0, description="Height of the table's top surface in the world frame, in metres; the target and obstacles stand on it.")
    add_box: bool = Field(default=True, description="Add the table box to every scene; false when obstacles.fixed holds your own table (the target then stands at top_z_m on it).")


class TargetConfig(RangeModel):
    """The object to grasp: a box placed uniformly in a region of the table top."""

    size_m: Size3 = Field(default=(0.05, 0.05, 0.12), description="Size (x, y, z) of the target box in metres; it stands on the table, turned to face the robot base. Each positive and at most 1000 m.")
    x_range_m: CoordinateRange = Field(default=(0.58, 0.75), description="Range (low, high) of the target centre's world x, drawn uniformly, in metres; within ±1000 m.")
    y_range_m: CoordinateRange = Field(default=(-0.3, 0.3), description="Range (low, high) of the target centre's world y, drawn uniformly, in metres; within ±1000 m.")


class ObstacleConfig(StrictModel):
    """Obstacle structure families, mixed with their weights."""

    families: Annotated[tuple[Family, ...], AsTuple, Field(max_length=64)] = Field(default=(
        RadialWallFamily(weight=0.75),
        CabinetFamily(weight=0.12),
        DoorWallFamily(weight=0.05),
        WallEndFamily(weight=0.04),
        ClutterFamily(weight=0.04),
    ), description="Structure families (at most 64), each chosen by its kind; a scene draws one with probability proportional to its weight.")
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

    max_attempts: int = Field(default=60, ge=1, le=1000, description="Scene draws per drawn family; after 5 families' worth of failed draws sampling stops with an error. At most 1000, and max_attempts x ik_restarts at most 10000 (IK solves of 2-4 ms: a scene's sampling stays within minutes).")
    ik_restarts: int = Field(default=3, ge=1, le=100, description="Initial guesses of the pre-grasp IK: the nominal posture plus ik_restarts - 1 random perturbations; at most 100.")
    ik_max_iterations: int = Field(default=100, ge=1, le=MAX_ITERATIONS)
    """SNOPT major iterations of the pre-grasp IK: the limit meant to bind, so that a scene
    does not depend on the machine's load; the time limit is only a safety net. At most 10000."""
    ik_time_limit_s: float = Field(default=1.0, gt=0.0, le=MAX_TIME_S)
    """Wall-clock safety net of one IK solve (2–4 ms on one core of a 2-core machine); a warning is logged if it fires. At most an hour."""
    ik_position_tolerance_m: float = Field(default=0.002, gt=0.0, le=MAX_SCENE_M, description="Allowed deviation of the tool point from the pre-grasp position, per axis, in metres.")
    ik_angle_tolerance_rad: float = Field(default=0.05, ge=0.0, le=3.141592653589793, description="Largest angle between the gripper axis and straight down at the pre-grasp pose, in radians; at most pi (any direction).")
    ik_min_distance_m: Length = Field(default=0.01, description="Clearance the pre-grasp IK keeps from collisions, in metres; 0 turns the constraint off.")
    start_clearance_m: Length = Field(default=0.02, description="Smallest clearance of the start posture from the scene's boxes, in metres; a closer start is redrawn.")

    @model_validator(mode="after")
    def _bounded_ik_work(self) -> RejectionConfig:
        if self.max_attempts * self.ik_restarts > 10_000:
            raise ValueError(f"ik_restarts: max_attempts x ik_restarts = {self.max_attempts} x "
                             f"{self.ik_restarts} = {self.max_attempts * self.ik_restarts} IK "
                             "solves per family drawn; at most 10000")
        return self


class SeedLibraryConfig(StrictModel):
    """The library: ``n_left + n_right`` seeds start → left/right posture → exploration point →
    goal, then ``n_direct`` seeds start → exploration point → goal. The exploration offsets are
    drawn once from ``library_seed`` and fixed per seed index."""

    n_left: int = Field(default=15, ge=0, le=MAX_SEEDS, description="Seeds that pass through the left-arm posture (the first seed indices); at most 1000 (MAX_SEEDS: every seed is optimized on every environment).")
    n_right: int = Field(default=15, ge=0, le=MAX_SEEDS, description="Seeds that pass through the right-arm posture (after the left ones); at most 1000.")
    n_direct: int = Field(default=0, ge=0, le=MAX_SEEDS, description="Seeds with no posture waypoint: start, exploration point, goal (after the right ones); at most 1000.")
    left_posture_rad: Joints | None = Field(default=None, description="The left-arm posture waypoint (planned joints); None = the shipped iiwa14's when neither posture is named, else one computed for the robot (elbow to the left of the shoulder-wrist plane, near start_q_rad, or mid-range when start_q_rad is the iiwa14's default and the robot is not).")
    right_posture_rad: Joints | None = Field(default=None, description="The right-arm posture waypoint; None = the shipped iiwa14's (the left one mirrored) when neither posture is named, else one computed for the robot (elbow to the right).")
    library_file: ExistingFile | None = Field(default=None, description="A seed library learned from data (python -m toolbox.manipulation.data_library): its seeds data_00... follow the others.")
    turn_postures_with_start: bool = Field(default=True, description="Turn both postures with the start's first joint, so the prefix stays short whatever the start's yaw.")
    perturbation_scale_rad: float = Field(default=0.6, ge=0.0, le=1000.0, description="Standard deviation, per joint, of the fixed exploration offsets, in radians (clipped into the joint limits); at most 1000.")
    library_seed: int = Field(default=20120613, ge=0, description="Random seed of the exploration offsets, so seed i means the same in every scene.")
    n_waypoints: int = Field(default=32, ge=4, le=MAX_WAYPOINTS, description="Waypoints of every seed and of the straight line, spaced evenly along the path; at most 1000 (MAX_WAYPOINTS: CHOMP's work and every stored trajectory grow with them).")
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
    max_iterations: int = Field(default=20, ge=1, le=MAX_ITERATIONS, description="Largest number of CHOMP iterations per seed; at most 10000, and max_iterations x seeds.n_waypoints x (1 + edge_samples) at most 5e6 (MAX_OPTIMIZER_WORK: about five minutes per seed).")
    time_limit_s: float = Field(default=10.0, gt=0.0, le=MAX_TIME_S)
    """A wall-clock safety net only (20 iterations take 20–60 ms on one core of a 2-core machine): the iteration budget
    binds; when the net fires the status says so (results then depend on load). At most an hour."""
    step_size: float = Field(default=0.05, gt=0.0, le=1e6)
    """Scale of the covariant step A⁻¹∇ (A⁻¹ unnormalized); at most 1e6 (``max_step_rad`` caps each step)."""
    smoothness_weight: float = Field(default=0.05, ge=0.0, le=1e6, description="Weight of the smoothness term in CHOMP's gradient; at most 1e6.")
    obstacle_weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Weight of the obstacle-cost term in CHOMP's gradient; at most 1e6.")
    epsilon_m: float = Field(default=0.06, gt=0.0, le=MAX_SCENE_M)
    """Clearance below which a sphere pays obstacle cost (CHOMP's ε)."""
    max_step_rad: float = Field(default=0.12, gt=0.0, le=1000.0)
    """Largest change of any waypoint in one iteration."""
    edge_samples: int = Field(default=0, ge=0, le=16)
    """Configurations sampled inside every edge whose obstacle gradient is spread onto the
    edge's two waypoints by their interpolation weights: CHOMP then sees an edge that cuts
    through a thin obstacle between two clear waypoints (a shelf board, a cage bar). 0: the
    waypoints only (each sample adds about one waypoint's cost per iteration)."""
    self_collision_weight: float = Field(default=0.0, ge=0.0, le=1e6)
    """Weight of a self-collision term that keeps pairs of the arm's spheres apart by
    ``self_collision_epsilon_m`` (pairs on different links whose bodies the checker does not
    filter and that never overlap at sampled self-collision-free configurations, the base's
    spheres included; :mod:`toolbox.manipulation.self_collision`); with it, early stopping also
    needs every pair ``early_stop_clearance_m`` apart. 0: no self-collision term."""
    self_collision_epsilon_m: float = Field(default=0.02, gt=0.0, le=MAX_SCENE_M)
    """Distance below which a sphere pair pays self-collision cost (the term's ε)."""
    early_stop: bool = True
    """Stop once every sphere clears every obstacle (and, with the self-collision term, every
    pair of spheres the other) by ``early_stop_clearance_m`` at the waypoints,
    at the edge samples (``edge_samples``) and at the edge midpoints (CHOMP's own model; the
    certificate still decides success)."""
    early_stop_clearance_m: Length = Field(default=0.015, description="Clearance every sphere must keep from every box for early_stop to end a run, in metres.")
    early_stop_ends: bool = False
    """Let the fixed ends lower the clearance early stopping asks for: to at most the smaller
    of the start's and the goal's own clearance (CHOMP's model, obstacles and pairs) less half
    its size. Without it a run whose goal sits closer than ``early_stop_clearance_m`` to an
    obstacle can never stop early: it spends its whole budget however clear it already is."""
    stall_iterations: int = Field(default=0, ge=0, le=MAX_ITERATIONS)
    """Stop a run once its obstacle cost (the self-collision term's included, over the
    waypoints and the edge samples) has not fallen below ``1 − stall_improvement`` times the
    cost it had when it last did, for this many iterations: a run stuck in a local minimum then
    stops instead of spending its whole budget (a run already at zero cost that early stopping
    did not end stops too; the certificate still decides success). 0: never. At most 10000."""
    stall_improvement: float = Field(default=0.01, gt=0.0, lt=1.0)
    """The relative fall of the obstacle cost that counts as progress for ``stall_iterations``."""


class KinematicTrajoptConfig(RangeModel):
    """Drake ``KinematicTrajectoryOptimization`` solved by SNOPT, always with limits."""

    kind: Literal["kinematic_trajopt"] = "kinematic_trajopt"
    max_iterations: int = Field(default=100, ge=1, le=MAX_ITERATIONS)
    """SNOPT major iterations: the limit that bounds the time (200 let single solves run to
    ~6 s on one core of a 2-core machine). At most 10000."""
    max_minor_iterations: int = Field(default=2000, ge=1, le=1_000_000)
    """SNOPT minor iterations (all major iterations together); at most 1e6."""
    time_limit_s: float = Field(default=30.0, gt=0.0, le=MAX_TIME_S)
    """A wall-clock safety net only: the iteration limits bind; when it fires the status says
    so (results then depend on the machine's load). At most an hour."""
    num_control_points: int = Field(default=10, ge=4, le=1000, description="Control points of the optimized B-spline trajectory; at most 1000 (SNOPT's problem grows with their square).")
    spline_order: int = Field(default=4, ge=2, le=10, description="Order of the B-spline (4 = cubic); at most 10, and below num_control_points.")
    num_collision_samples: int = Field(default=25, ge=2, le=10_000, description="Evenly spaced interior path points where the minimum-distance constraint is imposed; at most 10000 (one distance query each per iteration).")
    min_distance_m: Length = Field(default=0.03, description="Minimum distance between bodies required at the collision samples, in metres.")
    influence_distance_m: float = Field(default=0.08, gt=0.0, le=MAX_SCENE_M, description="Distance below which body pairs enter the minimum-distance constraint, in metres (above min_distance_m).")
    max_velocity_rad_s: float = Field(default=1.0, gt=0.0, le=1000.0, description="Joint velocity bound, in rad/s; it also sets the initial duration guess. At most 1000.")
    duration_range_s: Annotated[tuple[Duration, Duration], AsTuple] = Field(default=(0.5, 30.0), description="Allowed (low, high) trajectory duration, in seconds, each positive and at most a day; the initial guess is clipped to it.")

    @model_validator(mode="after")
    def _spline_fits(self) -> KinematicTrajoptConfig:
        if self.spline_order > self.num_control_points:
            raise ValueError(f"spline_order: a B-spline of order {self.spline_order} needs at "
                             f"least as many control points; num_control_points is "
                             f"{self.num_control_points}")
        return self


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
    start_yaw_range_rad: AngleRange = (-1.0, 1.0)
    """Joint 1 of the start is drawn from this range (added to ``start_q_rad[0]``)."""
    start_noise_rad: float = Field(default=0.0, ge=0.0, le=1000.0, description="Standard deviation of Gaussian noise added to every start joint, in radians; 0 = none; at most 1000.")
    pregrasp_offset_m: Length = Field(default=0.10, description="Height of the pre-grasp tool point above the target's top, in metres.")
    rejection: RejectionConfig = Field(default=RejectionConfig(), description="Rules a sampled scene must pass, with the pre-grasp IK settings.")
    seeds: SeedLibraryConfig = Field(default=SeedLibraryConfig(), description="The seed library: the actions the methods put in order.")
    optimizer: Optimizer = Field(default=ChompConfig(), description="Local optimizer run from every seed, chosen by its kind (chomp or kinematic_trajopt).")
    features: FeatureConfig = Field(default=FeatureConfig(), description="Features beyond the paper's 17 per seed.")
    dense_check_step_rad: float = Field(default=0.02, ge=1e-4, le=1000.0)
    """Edge step of the checker's sampled edge check (``collision.dense_check``): a quick
    test only; success is decided by ``certification``. At least 1e-4 rad (a finer step
    checks every radian of every edge more than 10000 times)."""
    certification: CertificationConfig = Field(default=CertificationConfig(), description="How a trajectory's success is proven.")
    postprocess: PostprocessConfig = Field(default=PostprocessConfig(), description="Shortcuts and TOPPRA timing of every certified trajectory.")
    failure_penalty_s: float = Field(default=40.0, ge=0.0, le=1e6, description="Cost of an action that fails, in seconds of the execution-time proxy; at most 1e6.")
    fallback: FallbackConfig = Field(default=FallbackConfig(), description="The complete planner behind the list (reference action rrt_connect).")
    max_speed_rad_s: float = Field(default=1.0, ge=1e-3, le=1000.0)
    """Joint speed of the paper's execution-time proxy (the cost), in [1e-3, 1000] rad/s (a
    slower speed makes every cost overflow the objective's scale)."""

    @model_validator(mode="after")
    def _bounded_optimizer_work(self) -> ManipulationConfig:
        optimizer, n_waypoints = self.optimizer, self.seeds.n_waypoints
        if isinstance(optimizer, ChompConfig):
            work = optimizer.max_iterations * n_waypoints * (1 + optimizer.edge_samples)
            if work > MAX_OPTIMIZER_WORK:
                raise ValueError(f"optimizer.max_iterations: max_iterations x seeds.n_waypoints x "
                                 f"(1 + edge_samples) = {optimizer.max_iterations} x {n_waypoints} "
                                 f"x {1 + optimizer.edge_samples} = {work:.3g} waypoint-iterations "
                                 f"per seed; at most {MAX_OPTIMIZER_WORK:.0e} (about five minutes)")
        return self

    def workload(self) -> Workload:
        """What one environment costs (``toolbox.workload``): every seed and reference action is
        optimized and stores its trajectory (waypoints x planned joints), 17 features (20 with
        ``features.seed_clearance``) and its outcomes. A library file's seeds are not counted."""
        seeds = self.seeds
        joints = max([len(self.start_q_rad), len(self.robot.joints or ())]
                     + [len(q) for q in _scene_configurations(self.scenes)])
        per_seed = 17 + 3 * self.features.seed_clearance + 6
        return Workload(
            actions=seeds.n_left + seeds.n_right + seeds.n_direct + 1 + self.fallback.enabled,
            actions_from="domain.seeds.n_left + n_right + n_direct and the reference actions",
            numbers_per_evaluation=seeds.n_waypoints * joints + per_seed,
            numbers_from=f"domain.seeds.n_waypoints x {joints} joints + {per_seed}",
            features_per_action=per_seed - 6)

    @model_validator(mode="after")
    def _target_supported(self) -> ManipulationConfig:
        if (problem := support_problem(self)) is not None:
            raise ValueError(f"table.top_z_m: {problem}")
        return self


def _scene_configurations(scenes) -> list[tuple[float, ...]]:
    """The start and goal configurations a scene source writes out (none for problem files)."""
    if not isinstance(scenes, SceneFiles):
        return []
    entries = [*scenes.train, *scenes.test]
    given = [scenes.start_rad, scenes.goal_rad, *(q for e in entries for q in (e.start_rad, e.goal_rad))]
    return [q for q in given if q is not None]
