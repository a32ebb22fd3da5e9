"""Scenario section ``domain.scenes``: scenes from files instead of the procedural families.

Plain pydantic data (no Drake). ``None`` (the default) keeps the procedural scenes of
``table``/``target``/``obstacles``. :class:`MoveItProblems` reads MoveIt planning-scene and
motion-plan request YAML files (the MotionBenchMaker benchmark's format): one environment per
problem, start and goal from its request, obstacles (boxes, cylinders, spheres) from its scene.
:class:`SceneFiles` reads environments from SDFormat (``.sdf``) and Drake model-directive
(``.dmd.yaml``) files, with start and goal configurations given in the scenario.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, model_validator

from toolbox.manipulation.robot.config import FolderReference, PlainFolderReference
from toolbox.scenario.schema import ExistingFile, StrictModel, check_files
from toolbox.manipulation.bounds import MAX_NAMES, AsTuple, Joints, Names
from toolbox.manipulation.bounds import (MAX_ITERATIONS, MAX_SCENE_M,
                                         MAX_TIME_S, Coordinate, CoordinateRange, Length, Size3, Vec2)
from toolbox.manipulation.scene.family_config import (
    CabinetFamily,
    ClutterBoxes,
    ClutterFamily,
    DoorWallFamily,
    Family,
    RadialWallFamily,
    RangeModel,
    WallEndFamily,
)
from toolbox.manipulation.scene.fixed import FixedObstacles, repeated_name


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


MBM_FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage",
                "table_pick", "table_under_pick")


SCENE_SUFFIXES = (".sdf", ".dmd.yaml")


class MoveItProblems(StrictModel):
    """Problem files in MoveIt's format, one folder per family (``sceneNNNN.yaml`` and
    ``requestNNNN.yaml`` pairs), split into train and test per family.

    A family in both ``train_families`` and ``test_families`` gives the first
    ``train_fraction`` of its problems (in an order shuffled once from ``split_seed`` and the
    family's name) to training and the rest to testing; a family in one list only gives all
    its problems to that split (``test_families: [cage]`` with the other six in
    ``train_families`` tests generalization to an unseen family). Environments of a split
    take the families in turn, so any count up to the split's size is a balanced sample.
    """

    kind: Literal["moveit_problems"] = "moveit_problems"
    problems: PlainFolderReference = Field(default="dataset://motionbenchmaker/panda/problems", description="Folder with one sub-folder of problem files per family: a path or dataset:// URL.")
    train_families: Names = Field(default=MBM_FAMILIES, description="Families whose problems train.")
    test_families: Names = Field(default=MBM_FAMILIES, description="Families whose problems test.")
    train_fraction: float = Field(default=0.5, gt=0.0, lt=1.0, description="Share of a family's problems that train when the family is in both lists.")
    split_seed: int = Field(default=0, ge=0, description="Seed of the per-family shuffle before the split.")
    world_frames: Names = Field(default=("world", "/world", ""), description="Frame ids that mean the world frame in the scene files (the robot's base link is accepted too).")

    @model_validator(mode="after")
    def _some_families(self) -> MoveItProblems:
        if not self.train_families or not self.test_families:
            raise ValueError("train_families and test_families each need at least one family")
        return self


def _file_entry(value: object) -> object:
    """A bare path is an entry with the list's start and goal."""
    return {"file": value} if isinstance(value, str) else value


class SceneFile(StrictModel):
    """One environment: a scene file and, optionally, its own start and goal."""

    file: ExistingFile = Field(description="An SDFormat (.sdf) or Drake model-directive (.dmd.yaml) file, relative to the scenario file; every proximity geometry in it is an obstacle.")
    start_rad: Joints | None = Field(default=None, description="Start positions of the planned joints (rad or m); None = scenes.start_rad.")
    goal_rad: Joints | None = Field(default=None, description="Goal positions of the planned joints (rad or m); None = scenes.goal_rad.")


Entries = Annotated[tuple[Annotated[SceneFile, BeforeValidator(_file_entry)], ...], AsTuple,
                    Field(max_length=MAX_NAMES)]


class SceneFiles(StrictModel):
    """Environments from scene files: SDFormat or model directives parsed by Drake (no robot
    in them), every box, cylinder, sphere and mesh (its convex hull) collision geometry an
    obstacle at its pose in the default context. An entry of ``train`` / ``test`` is a path or a mapping ``{file: ...,
    start_rad: [...], goal_rad: [...]}``; environment ``i`` of a split is its entry ``i``."""

    kind: Literal["scene_files"] = "scene_files"
    train: Entries = Field(description="Training environments: scene files (paths relative to the scenario file) or {file, start_rad, goal_rad} mappings; at most 10000 (every file is parsed before the run).")
    test: Entries = Field(description="Test environments, like train.")
    start_rad: Joints | None = Field(default=None, description="Start of every entry that gives none (planned joints, rad or m).")
    goal_rad: Joints | None = Field(default=None, description="Goal of every entry that gives none (planned joints, rad or m).")
    packages: dict[str, FolderReference] = Field(default_factory=dict, max_length=1000, description="Packages the files' package:// URLs name (e.g. a model directive's add_model file): NAME -> a folder (or its package.xml).")

    @model_validator(mode="after")
    def _complete_entries(self) -> SceneFiles:
        for split in ("train", "test"):
            if not getattr(self, split):
                raise ValueError(f"{split}: needs at least one scene file")
            for i, entry in enumerate(getattr(self, split)):
                if not entry.file.endswith(SCENE_SUFFIXES):
                    raise ValueError(f"{split}.{i}: {entry.file}: expected an SDFormat (.sdf) or "
                                     "model-directive (.dmd.yaml) file")
                for key in ("start_rad", "goal_rad"):
                    if getattr(entry, key) is None and getattr(self, key) is None:
                        raise ValueError(f"{split}.{i}: no {key}: give scenes.{key} for every "
                                         f"entry, or {key} in this entry")
        return self

    @model_validator(mode="after")
    def _scene_files_readable(self, info: ValidationInfo) -> SceneFiles:
        """As a scenario file loads: every scene file and every file it names is a regular
        file of bounded size (:mod:`toolbox.manipulation.robot.model_files`)."""
        if not check_files(info):
            return self
        from toolbox.manipulation.robot.model_files import check_model_files, package_folders
        from toolbox.safe_files import FileProblem

        try:
            folders = package_folders(self.packages)
        except FileProblem as problem:
            raise ValueError(f"packages: {problem}") from None
        for split in ("train", "test"):
            for i, entry in enumerate(getattr(self, split)):
                try:
                    check_model_files(entry.file, folders, "scene file")
                except FileProblem as problem:
                    raise ValueError(f"{split}.{i}.file: {problem}") from None
        return self


SceneSource = Annotated[MoveItProblems | SceneFiles, Field(discriminator="kind")]

__all__ = ["MBM_FAMILIES", "MoveItProblems", "SCENE_SUFFIXES", "SceneFile", "SceneFiles",
           "SceneSource"]
