"""The seed library as scenario data (``seeds``): how many posture and direct seeds, their
fixed exploration offsets, a library learned from data, the goal approach."""

from __future__ import annotations

from pydantic import Field, ValidationInfo, field_validator, model_validator

from toolbox.manipulation.bounds import MAX_SEEDS, MAX_WAYPOINTS, Joints, Vec3
from toolbox.scenario.schema import ExistingFile, StrictModel, check_files


class SeedLibraryConfig(StrictModel):
    """The library: ``n_left + n_right`` seeds start → left/right posture → exploration point →
    goal, then ``n_direct`` seeds start → exploration point → goal. The exploration offsets are
    drawn once from ``library_seed`` and fixed per seed index."""

    n_left: int = Field(default=15, ge=0, le=MAX_SEEDS, description="Seeds that pass through the left-arm posture (the first seed indices); at most 1000 (MAX_SEEDS: every seed is optimized on every environment).")
    n_right: int = Field(default=15, ge=0, le=MAX_SEEDS, description="Seeds that pass through the right-arm posture (after the left ones); at most 1000.")
    n_direct: int = Field(default=0, ge=0, le=MAX_SEEDS, description="Seeds with no posture waypoint: start, exploration point, goal (after the right ones); at most 1000.")
    left_posture_rad: Joints | None = Field(default=None, description="The left-arm posture waypoint (planned joints); None = the shipped iiwa14's when neither posture is named, else one computed for the robot (elbow to the left of the shoulder-wrist plane, near start_q_rad, or mid-range when start_q_rad is the iiwa14's default and the robot is not).")
    right_posture_rad: Joints | None = Field(default=None, description="The right-arm posture waypoint; None = the shipped iiwa14's (the left one mirrored) when neither posture is named, else one computed for the robot (elbow to the right).")
    library_file: ExistingFile | None = Field(default=None, description="A seed library learned from data (python -m toolbox.manipulation.library): its seeds data_00... follow the others.")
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
            from toolbox.manipulation.seeds.data import read_library

            read_library(path)
        return path

    @field_validator("goal_approach_axis")
    @classmethod
    def _nonzero_axis(cls, axis: tuple[float, float, float]) -> tuple[float, float, float]:
        if not any(axis):
            raise ValueError("the axis must not be the zero vector")
        return axis


