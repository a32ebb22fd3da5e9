"""The arm in Drake: its model file (``domain.robot``), the scene's RobotDiagram, and the numpy
kinematics read from the plant.

The default arm lives in ``robots/`` (``package://toolbox_robots/...``, the installed data
package ``toolbox_robots``); other arms come from a URDF or SDFormat file named in the
scenario (:class:`~toolbox.manipulation.robot.config.RobotConfig`). Nothing is downloaded: a
``dataset://`` model must have been fetched once by ``python -m toolbox.datasets fetch``.
Drake objects do not leave this folder: callers get :class:`SceneModel` (plant, context,
checker, all built once per scene inside a worker) or plain arrays
(:class:`~toolbox.manipulation.robot.kinematics.ArmKinematics`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common import Parallelism
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PrismaticJoint, RevoluteJoint
from pydrake.planning import (
    CollisionCheckerContext,
    RobotDiagram,
    RobotDiagramBuilder,
    SceneGraphCollisionChecker,
)
from pydrake.systems.framework import Context

from toolbox.domain import ConfigError
from toolbox.manipulation.robot import drake_log
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.drake_urdf import MeshProblem, urdf_for_drake
from toolbox.manipulation.robot.model_files import check_robot_files, package_folders
from toolbox.manipulation.robot.packages import (  # noqa: F401  (callers import them from here too)
    PACKAGE_NAME,
    ROBOTS_DIR,
    add_packages,
    add_toolbox_packages,
    first_line,
    resolve_reference,
    robot_package_map,
)
from toolbox.safe_files import FileProblem

logging.getLogger("drake").setLevel(logging.WARNING)  # not an INFO line per checker
drake_log.install()  # the parser's benign warnings: said once in run.log

DEFAULT_ROBOT = RobotConfig()
ARM_URL = DEFAULT_ROBOT.model


def make_parser(plant: MultibodyPlant, robot: RobotConfig = DEFAULT_ROBOT) -> Parser:
    parser = Parser(plant)
    robot_package_map(parser.package_map(), robot)
    return parser


_PARSED: set[str] = set()


def _parse(parser: Parser, robot: RobotConfig) -> list[ModelInstanceIndex]:
    """Parse the robot's model; Drake's warnings about the file are shown the first time only
    (a worker builds the same robot for every scene). A URDF with STL collision meshes is
    parsed as its text with the meshes converted to OBJ
    (:func:`~toolbox.manipulation.robot.drake_urdf.urdf_for_drake`)."""
    reference = robot.model
    path = resolve_reference(reference, parser.package_map())
    text = None
    if path.suffix.lower() == ".urdf":
        try:
            text = urdf_for_drake(path, package_folders(robot.packages))
        except (MeshProblem, FileProblem) as problem:
            raise ConfigError(("robot", "model"), str(problem)) from None
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    if reference in _PARSED:
        drake_log.setLevel(logging.ERROR)
    try:
        if text is not None:
            models = parser.AddModelsFromString(text, "urdf")
        elif reference.startswith("package://"):
            models = parser.AddModelsFromUrl(reference)
        else:
            models = parser.AddModels(str(path))
    except RuntimeError as error:  # Drake's parser reports a bad file as RuntimeError
        message = first_line(error)
        if text is not None:  # the lines of the text are the file's
            message = message.replace("<literal-string>.urdf:", f"{path}:")
        if "MakeConvexHull only applies to" in message:
            message += " Convert that collision mesh to .obj (a URDF's .stl is converted here)."
        raise ConfigError(("robot", "model"), f"{reference}: {message}") from None
    finally:
        drake_log.setLevel(level)
    _PARSED.add(reference)
    return models


def _joint_motion(joint, position: float) -> RigidTransform:
    """X_FM of a revolute or prismatic joint at ``position``."""
    if isinstance(joint, RevoluteJoint):
        return RigidTransform(RotationMatrix(AngleAxis(position, joint.revolute_axis())))
    if isinstance(joint, PrismaticJoint):
        return RigidTransform(np.asarray(joint.translation_axis()) * position)
    raise ConfigError(("robot", "held_positions"),
                      f"joint {joint.name()} is a {joint.type_name()} joint; only revolute and "
                      "prismatic joints can be held")


def _movable_joints(plant: MultibodyPlant, arm: ModelInstanceIndex) -> list:
    return [plant.get_joint(j) for j in plant.GetJointIndices(arm)
            if plant.get_joint(j).num_positions() > 0]


def add_robot(plant: MultibodyPlant, robot: RobotConfig = DEFAULT_ROBOT) -> ModelInstanceIndex:
    """Parse the robot into an unfinalized ``plant``, weld its base, weld the joints it does
    not plan at their held positions and apply the limit overrides. The model file and the
    files it names are checked (kinds and sizes) before Drake reads them."""
    parser = make_parser(plant, robot)  # checks the packages
    problem = check_robot_files(robot, ("model",))
    if problem is not None:
        raise ConfigError(("robot", problem[0]), problem[1])
    models = _parse(parser, robot)
    arm = models[0]
    if robot.base_link is not None and not plant.HasBodyNamed(robot.base_link, arm):
        raise ConfigError(("robot", "base_link"), f"no body {robot.base_link!r} in {robot.model}")
    base = (plant.GetBodyByName(robot.base_link, arm) if robot.base_link is not None
            else plant.get_body(plant.GetBodyIndices(arm)[0]))
    x, y, z, roll, pitch, yaw = robot.base_pose
    plant.WeldFrames(plant.world_frame(), base.body_frame(),
                     RigidTransform(RollPitchYaw(roll, pitch, yaw), [x, y, z]))
    movable = {j.name(): j for j in _movable_joints(plant, arm)}
    planned = list(robot.joints) if robot.joints is not None else list(movable)
    for name in [*planned, *robot.held_positions]:
        if name not in movable:
            raise ConfigError(("robot", "joints" if name in planned else "held_positions"),
                              f"no movable joint {name!r} in {robot.model}; it has "
                              f"{sorted(movable)}")
    for name, joint in movable.items():
        if name in planned:
            continue
        lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        position = robot.held_positions.get(name, float(np.clip(0.0, lo, hi)))
        X_FM = _joint_motion(joint, position)
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.WeldFrames(parent, child, X_FM)
    for field, setter in (("position", "set_position_limits"),
                          ("velocity", "set_velocity_limits"),
                          ("acceleration", "set_acceleration_limits")):
        _override_limits(plant, arm, planned, robot, field, setter)
    return arm


def _override_limits(plant, arm, planned, robot: RobotConfig, field: str, setter: str) -> None:
    if field == "position":
        lower, upper = robot.position_lower_rad, robot.position_upper_rad
        key = "position_lower_rad" if lower is not None else "position_upper_rad"
    else:
        key = "velocity_limits_rad_s" if field == "velocity" else "acceleration_limits_rad_s2"
        upper = getattr(robot, key)
        lower = None if upper is None else tuple(-v for v in upper)
    if lower is None and upper is None:
        return
    for values in (lower, upper):
        if values is not None and len(values) != len(planned):
            raise ConfigError(("robot", key), f"has {len(values)} values for {len(planned)} "
                              "planned joints")
    for i, name in enumerate(planned):
        joint = plant.GetJointByName(name, arm)
        lo = [lower[i]] if lower is not None else getattr(joint, f"{field}_lower_limits")()
        hi = [upper[i]] if upper is not None else getattr(joint, f"{field}_upper_limits")()
        if not np.all(np.asarray(lo, dtype=float) <= np.asarray(hi, dtype=float)):  # Drake aborts
            source = {True: "given here", False: f"of {robot.model}"}
            raise ConfigError(("robot", key), f"joint {name}: the lower {field} limit {lo[0]:g} "
                              f"({source[lower is not None]}) is above the upper one {hi[0]:g} "
                              f"({source[upper is not None]})")
        getattr(joint, setter)(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))


@dataclass
class SceneModel:
    """Drake objects of one scene, built once per scene in the process that evaluates it."""

    checker: SceneGraphCollisionChecker
    diagram: RobotDiagram
    plant: MultibodyPlant
    arm: ModelInstanceIndex
    checker_context: CollisionCheckerContext  # standalone: ours, not the checker's own
    context: Context  # its RobotDiagram context
    plant_context: Context
    robot: RobotConfig = DEFAULT_ROBOT

    def tool_frame(self):
        return tool_frame(self.plant, self.arm, self.robot)


def tool_frame(plant: MultibodyPlant, arm: ModelInstanceIndex, robot: RobotConfig):
    """The robot's tool frame (``robot.tool_frame``, or the last planned joint's child)."""
    if robot.tool_frame is None:
        return chain_joints(plant, arm, robot)[-1].child_body().body_frame()
    if not plant.HasFrameNamed(robot.tool_frame, arm):
        raise ConfigError(("robot", "tool_frame"), f"no frame {robot.tool_frame!r} in "
                          f"{robot.model}")
    return plant.GetFrameByName(robot.tool_frame, arm)


def chain_joints(plant: MultibodyPlant, arm: ModelInstanceIndex, robot: RobotConfig) -> list:
    """The planned joints, base to tip (they are the plant's only movable joints)."""
    movable = _movable_joints(plant, arm)
    if robot.joints is None:
        return movable
    by_name = {j.name(): j for j in movable}
    return [by_name[name] for name in robot.joints]


def add_arm_and_scene(plant: MultibodyPlant, scene_sdf: str | None = None,
                      robot: RobotConfig = DEFAULT_ROBOT) -> ModelInstanceIndex:
    """Add the arm and, if given, a scene's static SDFormat model to an unfinalized
    ``plant``; for builders of one's own (e.g. with a MeshcatVisualizer)."""
    arm = add_robot(plant, robot)
    if scene_sdf is not None:
        parser = make_parser(plant, robot)
        parser.SetAutoRenaming(True)
        parser.AddModelsFromString(scene_sdf, "sdf")
    return arm


def build_robot_diagram(scene_sdf: str | None = None, robot: RobotConfig = DEFAULT_ROBOT
                        ) -> tuple[RobotDiagram, ModelInstanceIndex]:
    """RobotDiagram (plant + scene graph) of the arm and, if given, a scene."""
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    arm = add_arm_and_scene(plant, scene_sdf, robot)
    plant.Finalize()
    return builder.Build(), arm


def build_scene_model(scene_sdf: str | None, edge_step_rad: float,
                      robot: RobotConfig = DEFAULT_ROBOT) -> SceneModel:
    """RobotDiagram + SceneGraphCollisionChecker (environment and self collision) of a scene;
    the SRDF's ``disable_collisions`` pairs are filtered."""
    diagram, arm = build_robot_diagram(scene_sdf, robot)
    checker = SceneGraphCollisionChecker(
        model=diagram,
        robot_model_instances=[arm],
        edge_step_size=edge_step_rad,
        env_collision_padding=0.0,
        self_collision_padding=0.0,
        implicit_context_parallelism=Parallelism(1),
    )
    plant = checker.plant()
    if robot.srdf is not None:  # an SRDF may name links the model lacks: skipped
        from toolbox.manipulation.robot.srdf import disabled_pairs

        for a, b in disabled_pairs(resolve_reference(robot.srdf)):
            if plant.HasBodyNamed(a, arm) and plant.HasBodyNamed(b, arm):
                checker.SetCollisionFilteredBetween(plant.GetBodyByName(a, arm),
                                                    plant.GetBodyByName(b, arm), True)
    for i, pair in enumerate(robot.disable_collisions):
        for name in pair:
            if not plant.HasBodyNamed(name, arm):
                raise ConfigError(("robot", "disable_collisions", i), f"no body {name!r} in "
                                  f"{robot.model}")
        checker.SetCollisionFilteredBetween(*(plant.GetBodyByName(n, arm) for n in pair), True)
    model = checker.model()
    checker_context = checker.MakeStandaloneModelContext()
    return SceneModel(
        checker=checker,
        diagram=model,
        plant=model.plant(),
        arm=arm,
        checker_context=checker_context,
        context=checker_context.model_context(),
        plant_context=checker_context.plant_context(),
        robot=robot,
    )


#: the group of the obstacle shapes that :func:`load_scene` adds to a robot-only model
SCENE_GROUP = "scene obstacles"
#: the most obstacles :func:`load_scene` adds to a robot-only model; a larger scene is parsed
#: with the robot in one pass (:func:`build_scene_model`). Each added shape updates the collision
#: filter of every context the checker has, at a cost that grows with the shapes already there
#: (250 shapes: seconds, 1000: minutes), while one pass costs the robot's parse once (about as
#: much as adding 64 shapes to the MotionBenchMaker Panda)
ADDED_SHAPES_MAX = 64


def scene_shapes(scene_sdf: str, robot: RobotConfig = DEFAULT_ROBOT) -> list:
    """Every proximity geometry of a scene's SDFormat as ``(shape, X_WG)``, read from a plant
    that holds the scene alone: bit for bit what a plant loading the scene with the robot has."""
    from pydrake.geometry import Role

    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    parser = make_parser(plant, robot)
    parser.SetAutoRenaming(True)
    parser.AddModelsFromString(scene_sdf, "sdf")
    plant.Finalize()
    diagram = builder.Build()
    scene_graph = diagram.scene_graph()
    context = scene_graph.GetMyContextFromRoot(diagram.CreateDefaultContext())
    query = scene_graph.get_query_output_port().Eval(context)
    inspector = query.inspector()
    # copies: the shapes and poses belong to this function's diagram, which dies on return
    return [(inspector.GetShape(g).Clone(), RigidTransform(query.GetPoseInWorld(g)))
            for g in inspector.GetAllGeometryIds(Role.kProximity)]


def load_scene(model: SceneModel, scene_sdf: str) -> SceneModel:
    """``model`` (built without a scene) with the obstacles of ``scene_sdf`` in place of the
    ones loaded before: the checker's added shapes, on the world body, in every context it
    has (distances and collisions are those of a model built with the scene; loading costs a
    small parse, not the robot's). Objects taken from ``model`` before see the new scene."""
    checker = model.checker
    shapes = scene_shapes(scene_sdf, model.robot)  # a scene that does not parse changes nothing
    checker.RemoveAllAddedCollisionShapes(SCENE_GROUP)
    world = model.plant.world_body()
    for shape, X_WG in shapes:
        if not checker.AddCollisionShapeToBody(SCENE_GROUP, world, shape, X_WG):
            raise ValueError(f"the checker refused a scene shape ({type(shape).__name__})")
    return model


def resolve_arm_path(robot: RobotConfig = DEFAULT_ROBOT) -> Path:
    """File path of the robot's model file (for tools that do not read package URLs)."""
    return resolve_reference(robot.model, robot_package_map(PackageMap(), robot))


__all__ = [
    "ADDED_SHAPES_MAX",
    "ARM_URL",
    "DEFAULT_ROBOT",
    "ROBOTS_DIR",
    "SceneModel",
    "add_arm_and_scene",
    "add_robot",
    "add_toolbox_packages",
    "load_scene",
    "scene_shapes",
    "build_robot_diagram",
    "build_scene_model",
    "chain_joints",
    "resolve_reference",
    "tool_frame",
]
