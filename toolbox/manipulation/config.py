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
:mod:`toolbox.manipulation.scene.family_config`, the bounds of every value in
:mod:`toolbox.manipulation.bounds`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from toolbox.manipulation.bounds import (MAX_OPTIMIZER_WORK, AngleRange, Joints, Length)
from toolbox.manipulation.judge.config import CertificationConfig, PostprocessConfig
from toolbox.manipulation.optimize.config import FallbackConfig
from toolbox.manipulation.scene.family_config import (
    RangeModel,
)
from toolbox.manipulation.scene.fixed import support_problem
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.scene.config import SceneSource
from toolbox.scenario.schema import StrictModel
from toolbox.manipulation.scene.config import SceneFiles
from toolbox.workload import Workload
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.manipulation.robot.config import DEFAULT_START_Q
from toolbox.manipulation.scene.config import ObstacleConfig
from toolbox.manipulation.optimize.config import Optimizer
from toolbox.manipulation.scene.config import RejectionConfig
from toolbox.manipulation.seeds.config import SeedLibraryConfig
from toolbox.manipulation.scene.config import TableConfig
from toolbox.manipulation.scene.config import TargetConfig


class FeatureConfig(StrictModel):
    """Features beyond the paper's 17 per seed (``features.py``)."""

    seed_clearance: bool = False
    """Three more per-seed features measured over every waypoint of the seed, not only at its
    quarter points: the smallest sphere clearance, the summed penetration depth and the
    fraction of waypoints in collision (CHOMP's sphere model). Off, a run's features are the
    paper's."""


class ManipulationConfig(RangeModel):
    """The manipulation domain: an arm planning among obstacles, in procedural table scenes or scenes from files."""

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
