"""Scenario section ``domain.robot``: which arm plans, read from a URDF or SDFormat file.

Plain pydantic data (no Drake): the model file, the package paths its ``package://`` URLs
need, the base weld, the planned joints (by name; every other movable joint is welded at a
given position), the tool frame, an optional SRDF whose ``disable_collisions`` pairs are
filtered, an optional *spherized* model whose collision spheres CHOMP uses, and limits that
override the model's. The defaults are the shipped 7-DOF iiwa14 (``robots/``).

File references are written three ways, resolved when the model is built:

- ``package://NAME/...``: a package of ``packages`` or the shipped ``toolbox_robots``;
- ``dataset://NAME/...``: a folder that ``python -m toolbox.datasets fetch NAME`` put in the
  user's cache (nothing downloads while a scenario runs);
- a path, relative to the scenario file (resolved when the scenario loads).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field, ValidationInfo, model_validator

from toolbox.manipulation.bounds import MAX_JOINTS, MAX_NAMES, AsTuple, Coordinate, JointValue
from toolbox.scenario.schema import StrictModel, check_files


#: Start posture of the arm: hand retracted above the near edge of the table, gripper down.
DEFAULT_START_Q = (0.0, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0)


DEFAULT_MODEL = "package://toolbox_robots/toolbox_iiwa14/urdf/iiwa14_primitive.urdf"
URL_SCHEMES = ("package://", "dataset://")


def _file_reference(value: str, info: ValidationInfo) -> str:
    """Keep ``package://`` and ``dataset://`` URLs as written (their folders are found when the
    model is built); resolve a path against the scenario file's folder and require it."""
    from toolbox.scenario.schema import _existing_file

    if value.startswith(URL_SCHEMES):
        if len(value.split("://", 1)[1].split("/", 1)) < 2:
            raise ValueError(f"{value!r}: expected SCHEME://NAME/path/inside")
        return value
    return _existing_file(value, info)


def _folder_reference(value: str, info: ValidationInfo) -> str:
    """Like a file reference, but a folder (or a ``package.xml``) is expected."""
    return _folder(value, info, package_xml=True)


def _plain_folder_reference(value: str, info: ValidationInfo) -> str:
    """Like a file reference, but a folder (of a bounded number of entries) is expected."""
    return _folder(value, info, package_xml=False)


def _folder(value: str, info: ValidationInfo, package_xml: bool) -> str:
    from pathlib import Path

    from toolbox.manipulation.robot.model_files import MAX_PACKAGE_XML_BYTES
    from toolbox.safe_files import FileProblem, check_regular_file, list_folder

    if value.startswith(URL_SCHEMES):
        return value
    base = (info.context or {}).get("base_dir")
    path = Path(value) if Path(value).is_absolute() or base is None else Path(base) / value
    try:
        list_folder(path)
    except FileProblem as problem:
        if problem.missing:
            raise ValueError(f"folder not found: {path}") from None
        if problem.kind is None:  # unreadable, or too many entries
            raise ValueError(str(problem)) from None
        if problem.kind != "a regular file" or not package_xml:
            raise ValueError(f"not a folder: {path} (it is {problem.kind})") from None
        try:
            check_regular_file(path, MAX_PACKAGE_XML_BYTES, "package.xml")
        except FileProblem as problem:
            raise ValueError(str(problem)) from None
    return str(path.resolve())


FileReference = Annotated[str, AfterValidator(_file_reference)]
FolderReference = Annotated[str, AfterValidator(_folder_reference)]
PlainFolderReference = Annotated[str, AfterValidator(_plain_folder_reference)]
Limits = Annotated[tuple[JointValue, ...], AsTuple, Field(max_length=MAX_JOINTS)]
Rate = Annotated[float, Field(gt=0.0, le=1e6)]
Rates = Annotated[tuple[Rate, ...], AsTuple, Field(max_length=MAX_JOINTS)]
Pose6 = Annotated[tuple[Coordinate, Coordinate, Coordinate, JointValue, JointValue, JointValue], AsTuple]


class RobotConfig(StrictModel):
    """The arm: a model file, where it stands, which joints plan and where the tool is."""

    model: FileReference = Field(default=DEFAULT_MODEL, description="URDF or SDFormat file of the robot: package://NAME/..., dataset://NAME/... or a path relative to the scenario file.")
    packages: dict[str, FolderReference] = Field(default_factory=dict, max_length=1000, description="Packages the model's package:// URLs name: NAME -> a folder (or its package.xml), a path or dataset:// URL.")
    base_link: str | None = Field(default="iiwa_link_0", description="Body welded to the world at base_pose; None = the model's first body.")
    base_pose: Pose6 = Field(default=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), description="Pose of base_link in the world: x, y, z in metres (within ±1000 m), roll, pitch, yaw in radians (within ±1000).")
    joints: Annotated[tuple[str, ...], AsTuple, Field(max_length=MAX_JOINTS)] | None = Field(default=None, description="Planned joints, base to tip, by name (at most 64); None = every movable joint of the model, in its order. They must form a serial chain of revolute and prismatic joints.")
    held_positions: dict[str, JointValue] = Field(default_factory=dict, max_length=MAX_NAMES, description="Positions (rad or m) at which movable joints that are not planned are welded; an unplanned joint not listed is welded at 0 (clipped into its limits).")
    tool_frame: str | None = Field(default="gripper_tcp", description="Frame whose origin is the tool point (pre-grasp IK, features, pictures); None = the last planned joint's child body.")
    srdf: FileReference | None = Field(default=None, description="SRDF file whose disable_collisions pairs are filtered from self-collision checks.")
    disable_collisions: Annotated[tuple[Annotated[tuple[str, str], AsTuple], ...], AsTuple, Field(max_length=MAX_NAMES)] = Field(default=(), description="More pairs of robot bodies [a, b] whose collisions are filtered (beside the SRDF's), e.g. two parts of a wrist whose models overlap.")
    collision_spheres: FileReference | None = Field(default=None, description="A spherized model of the same robot (same body names) whose sphere collision geometry CHOMP uses; None = spheres generated from the model's collision geometry. Success is always decided on the model's own geometry.")
    position_lower_rad: Limits | None = Field(default=None, description="Lower position limits of the planned joints, overriding the model's; each within ±1000 and at most the joint's upper limit.")
    position_upper_rad: Limits | None = Field(default=None, description="Upper position limits of the planned joints, overriding the model's; each within ±1000.")
    velocity_limits_rad_s: Rates | None = Field(default=None, description="Velocity limits of the planned joints (TOPPRA), overriding the model's; each positive (the joint moves from -v to v) and at most 1e6.")
    acceleration_limits_rad_s2: Rates | None = Field(default=None, description="Acceleration limits of the planned joints (TOPPRA), overriding the model's (postprocess.acceleration_limit_rad_s2 fills in where both are missing); each positive and at most 1e6.")

    @model_validator(mode="after")
    def _limits_ordered(self) -> RobotConfig:
        """Lower limits at most the upper ones (Drake aborts otherwise), one per planned joint."""
        lower, upper = self.position_lower_rad, self.position_upper_rad
        if lower is not None and upper is not None:
            if len(lower) != len(upper):
                raise ValueError(f"position_upper_rad: has {len(upper)} values; position_lower_rad "
                                 f"has {len(lower)}")
            for i, (lo, hi) in enumerate(zip(lower, upper)):
                if lo > hi:
                    name = f" ({self.joints[i]})" if self.joints and i < len(self.joints) else ""
                    raise ValueError(f"position_lower_rad.{i}: the lower limit {lo:g} of joint {i}"
                                     f"{name} is above its upper limit {hi:g}")
        for key in ("position_lower_rad", "position_upper_rad", "velocity_limits_rad_s",
                    "acceleration_limits_rad_s2"):
            values = getattr(self, key)
            if values is not None and self.joints is not None and len(values) != len(self.joints):
                raise ValueError(f"{key}: has {len(values)} values for {len(self.joints)} planned "
                                 "joints")
        return self

    @model_validator(mode="after")
    def _model_files_readable(self, info: ValidationInfo) -> RobotConfig:
        """As a scenario file loads: the model files and every file they name are regular
        files of bounded size (:mod:`toolbox.manipulation.robot.model_files`)."""
        if check_files(info):
            from toolbox.manipulation.robot.model_files import check_robot_files

            problem = check_robot_files(self)
            if problem is not None:
                raise ValueError(f"{problem[0]}: {problem[1]}")
        return self

    @model_validator(mode="after")
    def _model_files_usable(self, info: ValidationInfo) -> RobotConfig:
        """As a scenario file loads: the model files' joint limits and collision meshes."""
        if check_files(info):
            from toolbox.manipulation.robot.model_values import robot_problem

            if (problem := robot_problem(self)) is not None:
                raise ValueError(problem)
        return self

    def is_default(self) -> bool:
        """Whether this is the shipped iiwa14 as the toolbox ships it."""
        return self == RobotConfig()


__all__ = ["DEFAULT_MODEL", "RobotConfig"]
