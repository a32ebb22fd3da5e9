"""The arm in Drake: PackageMap, the scene's RobotDiagram, and the numpy kinematics read from it.

The arm model lives in ``robots/`` (``package://toolbox_robots/...``), installed as the data
package ``toolbox_robots`` and found through ``importlib.resources``; nothing is downloaded.
Drake objects do not leave this folder: callers get :class:`SceneModel` (plant, context,
checker, all built once per scene inside a worker) or plain arrays
(:class:`~toolbox.manipulation.kinematics.ArmKinematics`).
"""

from __future__ import annotations

import functools
import importlib.resources
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common import Parallelism
from pydrake.geometry import Capsule, Cylinder, Sphere
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.planning import (
    CollisionCheckerContext,
    RobotDiagram,
    RobotDiagramBuilder,
    SceneGraphCollisionChecker,
)
from pydrake.systems.framework import Context

from toolbox.manipulation.boxes import Box
from toolbox.manipulation.kinematics import N_JOINTS, ArmKinematics

# Drake logs an INFO line per collision checker; keep its warnings and errors only.
logging.getLogger("drake").setLevel(logging.WARNING)

PACKAGE_NAME = "toolbox_robots"
ROBOTS_DIR = Path(str(importlib.resources.files(PACKAGE_NAME)))
ARM_URL = "package://toolbox_robots/toolbox_iiwa14/urdf/iiwa14_primitive.urdf"
ARM_MODEL_NAME = "toolbox_iiwa14"
BASE_LINK = "iiwa_link_0"
TOOL_FRAME = "gripper_tcp"
LINK_NAMES = tuple(f"iiwa_link_{i}" for i in range(N_JOINTS + 1))
#: spacing of the CHOMP spheres along a capsule axis: a fraction of the radius, at least
#: ``MIN_SPHERE_SPACING_M``; thin capsules get fewer, slightly inflated spheres that cover them
SPHERE_SPACING = 0.9
MIN_SPHERE_SPACING_M = 0.04


def add_toolbox_packages(package_map: PackageMap) -> PackageMap:
    """Register ``toolbox_robots`` (the installed ``robots/`` folder) in ``package_map``."""
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(ROBOTS_DIR / "package.xml"))
    return package_map


def make_parser(plant: MultibodyPlant) -> Parser:
    parser = Parser(plant)
    add_toolbox_packages(parser.package_map())
    return parser


def arm_url() -> str:
    return ARM_URL


def resolve_arm_path() -> Path:
    """File path of the arm's URDF (for tools that do not read package URLs)."""
    package_map = add_toolbox_packages(PackageMap())
    return Path(package_map.GetPath(PACKAGE_NAME)) / "toolbox_iiwa14/urdf/iiwa14_primitive.urdf"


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

    def tool_frame(self):
        return self.plant.GetFrameByName(TOOL_FRAME, self.arm)


def add_arm_and_scene(plant: MultibodyPlant, scene_sdf: str | None = None) -> ModelInstanceIndex:
    """Add the arm (welded at the world origin) and, if given, a scene's static SDFormat model
    to an unfinalized ``plant``; for builders of one's own (e.g. with a MeshcatVisualizer)."""
    parser = make_parser(plant)
    (arm,) = parser.AddModelsFromUrl(ARM_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_LINK, arm))
    if scene_sdf is not None:
        parser.SetAutoRenaming(True)
        parser.AddModelsFromString(scene_sdf, "sdf")
    return arm


def build_robot_diagram(scene_sdf: str | None = None) -> tuple[RobotDiagram, ModelInstanceIndex]:
    """RobotDiagram (plant + scene graph) of the arm and, if given, a scene."""
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    arm = add_arm_and_scene(plant, scene_sdf)
    plant.Finalize()
    return builder.Build(), arm


def build_scene_model(scene_sdf: str | None, edge_step_rad: float) -> SceneModel:
    """RobotDiagram + SceneGraphCollisionChecker (environment and self collision) of a scene."""
    diagram, arm = build_robot_diagram(scene_sdf)
    checker = SceneGraphCollisionChecker(
        model=diagram,
        robot_model_instances=[arm],
        edge_step_size=edge_step_rad,
        env_collision_padding=0.0,
        self_collision_padding=0.0,
        implicit_context_parallelism=Parallelism(1),
    )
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
    )


def _shape_spheres(shape, X_LG: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Spheres covering a capsule, cylinder or sphere given in link frame by ``X_LG``."""
    R, p = X_LG[:3, :3], X_LG[:3, 3]
    if isinstance(shape, Sphere):
        return [(p.copy(), shape.radius())]
    if isinstance(shape, (Capsule, Cylinder)):
        radius, length = shape.radius(), shape.length()
        if isinstance(shape, Cylinder):
            # cover the cylinder's rim: spheres of the radius along the shortened axis
            length = max(length - radius, 0.0)
        spacing = max(SPHERE_SPACING * radius, MIN_SPHERE_SPACING_M)
        n = max(int(np.ceil(length / spacing)) + 1, 1)
        ts = np.linspace(-length / 2, length / 2, n) if n > 1 else np.zeros(1)
        gap = length / (n - 1) if n > 1 else 0.0
        # inflate so the spheres' union covers the capsule between neighbouring centres
        cover = float(np.sqrt(radius**2 + (0.5 * gap) ** 2)) if gap > radius else radius
        return [(p + R[:, 2] * t, cover) for t in ts]
    raise ValueError(f"unsupported collision shape {type(shape).__name__} on the arm")


@functools.cache
def arm_kinematics() -> ArmKinematics:
    """Read the numpy kinematic model (and CHOMP's spheres) from the Drake plant, once."""
    diagram, arm = build_robot_diagram(None)
    plant = diagram.plant()
    context = plant.CreateDefaultContext()
    inspector = diagram.scene_graph().model_inspector()
    link_bodies = [plant.GetBodyByName(name, arm) for name in LINK_NAMES]
    joints = [plant.GetJointByName(f"iiwa_joint_{i}", arm) for i in range(1, N_JOINTS + 1)]
    parent_poses = []
    for i, joint in enumerate(joints):
        if joint.parent_body().index() != link_bodies[i].index():
            raise ValueError(f"{joint.name()} does not connect {LINK_NAMES[i]}")
        if not np.allclose(joint.revolute_axis(), [0.0, 0.0, 1.0]):
            raise ValueError(f"{joint.name()} must turn about its frame's z axis")
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4()
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame().GetAsMatrix4()
        if not np.allclose(X_CM, np.eye(4)):
            raise ValueError(f"{joint.name()}: child frame must coincide with the child link")
        parent_poses.append(X_PF)
    tool = plant.GetFrameByName(TOOL_FRAME, arm)
    X_L7_T = plant.CalcRelativeTransform(context, link_bodies[7].body_frame(), tool)

    centers, radii, links = [], [], []
    for body in plant.GetBodyIndices(arm):
        body = plant.get_body(body)
        if body.index() == link_bodies[0].index():
            continue  # the base does not move
        # the moving link this body is welded to (itself for links 1..7)
        welded = {b.index() for b in plant.GetBodiesWeldedTo(body)} | {body.index()}
        matches = [k for k in range(1, N_JOINTS + 1) if link_bodies[k].index() in welded]
        if len(matches) != 1:
            raise ValueError(f"body {body.name()} is not on exactly one moving link")
        link_k = matches[0]
        X_Lk_B = plant.CalcRelativeTransform(context, link_bodies[link_k].body_frame(), body.body_frame())
        for geometry in plant.GetCollisionGeometriesForBody(body):
            X_BG = inspector.GetPoseInFrame(geometry).GetAsMatrix4()
            for center, radius in _shape_spheres(
                inspector.GetShape(geometry), X_Lk_B.GetAsMatrix4() @ X_BG
            ):
                centers.append(center)
                radii.append(radius)
                links.append(link_k)
    limits_lo = plant.GetPositionLowerLimits()
    limits_hi = plant.GetPositionUpperLimits()
    return ArmKinematics(
        X_W_L0=np.eye(4),
        joint_parent_poses=np.array(parent_poses),
        X_L7_T=X_L7_T.GetAsMatrix4(),
        q_lower=np.asarray(limits_lo, dtype=float),
        q_upper=np.asarray(limits_hi, dtype=float),
        sphere_link=np.array(links, dtype=int),
        sphere_center_L=np.array(centers),
        sphere_radius=np.array(radii),
    )


def boxes_to_sdf(boxes: Sequence[Box], model_name: str = "scene", note: str = "") -> str:
    """A static SDFormat model with one collision + visual box per obstacle."""
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- {note} -->" if note else "<!-- toolbox manipulation scene -->",
        '<sdf version="1.9">',
        f'  <model name="{model_name}">',
        "    <static>true</static>",
        '    <link name="obstacles">',
    ]
    for box in boxes:
        x, y, z = box.center_m
        sx, sy, sz = box.size_m
        pose = f"<pose>{x:.6f} {y:.6f} {z:.6f} 0 0 {box.yaw_rad:.6f}</pose>"
        geometry = f"<geometry><box><size>{sx:.6f} {sy:.6f} {sz:.6f}</size></box></geometry>"
        colour = "0.2 0.7 0.2 1" if box.name == "target" else (
            "0.55 0.4 0.25 1" if box.name == "table" else "0.45 0.5 0.7 1"
        )
        lines.append(f'      <collision name="{box.name}">{pose}{geometry}</collision>')
        lines.append(
            f'      <visual name="{box.name}">{pose}{geometry}'
            f"<material><diffuse>{colour}</diffuse></material></visual>"
        )
    lines += ["    </link>", "  </model>", "</sdf>", ""]
    return "\n".join(lines)


__all__ = [
    "ARM_URL",
    "ROBOTS_DIR",
    "SceneModel",
    "add_arm_and_scene",
    "add_toolbox_packages",
    "arm_kinematics",
    "boxes_to_sdf",
    "build_robot_diagram",
    "build_scene_model",
]
