"""Read a robot's serial chain from its Drake plant: the numpy kinematics and CHOMP's spheres.

"Link ``k``" is the frame that planned joint ``k`` moves (the joint's child-side frame), link 0
the base body. Every robot body is welded to exactly one link. The fixed transforms are
composed from the model's own fixed poses (no round trip through world poses where the
model gives them directly), so the shipped iiwa's arrays are bit-identical to its
hand-written predecessor's.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import BodyIndex, PrismaticJoint, RevoluteJoint

from toolbox.domain import ConfigError
from toolbox.manipulation.robot.kinematics import PRISMATIC, REVOLUTE, ArmKinematics
from toolbox.manipulation.robot.plant import build_robot_diagram, chain_joints, tool_frame
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.spheres import shape_spheres
import functools
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT


@functools.cache
def _kinematics(robot_json: str):
    from toolbox.manipulation.robot.chain import read_kinematics

    return read_kinematics(RobotConfig.model_validate_json(robot_json))


def arm_kinematics(robot: RobotConfig = DEFAULT_ROBOT):
    """The numpy kinematic model (and CHOMP's spheres) of ``robot``, read once per process."""
    return _kinematics(robot.model_dump_json())


_EYE = np.eye(4)


def _compose(*transforms: np.ndarray) -> np.ndarray:
    """Product of 4x4 transforms, skipping exact identities (they would only add rounding)."""
    out = None
    for X in transforms:
        if np.array_equal(X, _EYE):
            continue
        out = X.copy() if out is None else out @ X
    return _EYE.copy() if out is None else out


class Chain:
    """The planned joints of a finalized plant, their link frames and which link each body
    rides on."""

    def __init__(self, plant, arm, robot: RobotConfig) -> None:
        self.plant, self.arm, self.robot = plant, arm, robot
        self.context = plant.CreateDefaultContext()
        self.joints = chain_joints(plant, arm, robot)
        for joint in self.joints:
            if not isinstance(joint, (RevoluteJoint, PrismaticJoint)):
                raise ConfigError(("robot", "joints"), f"joint {joint.name()} is a "
                                  f"{joint.type_name()} joint; the kinematics support revolute "
                                  "and prismatic joints (hold the others)")
        welded_to_world = plant.GetBodiesWeldedTo(plant.world_body())
        robot_bodies = {int(i) for i in plant.GetBodyIndices(arm)}
        base_body = [b for b in welded_to_world if int(b.index()) in robot_bodies]
        if not base_body:
            raise ConfigError(("robot", "base_link"), "no robot body is welded to the world")
        self.base = base_body[0] if robot.base_link is None else plant.GetBodyByName(
            robot.base_link, arm)
        self.link_body = [self.base] + [j.child_body() for j in self.joints]
        self.link_of = {}
        for index in plant.GetBodyIndices(arm):
            body = plant.get_body(index)
            welded = {b.index() for b in plant.GetBodiesWeldedTo(body)} | {body.index()}
            matches = [k for k, link in enumerate(self.link_body) if link.index() in welded]
            if len(matches) != 1:
                raise ConfigError(("robot", "joints"), f"body {body.name()} moves with "
                                  f"{len(matches)} planned links; the planned joints must form "
                                  "one serial chain (hold the joints of other branches)")
            self.link_of[int(index)] = matches[0]
        for i, joint in enumerate(self.joints):
            if self.link_of.get(int(joint.parent_body().index())) != i:
                raise ConfigError(("robot", "joints"), f"joint {joint.name()} does not follow "
                                  f"{self.joints[i - 1].name() if i else 'the base'}: list the "
                                  "planned joints base to tip along one chain")

    def link_frame(self, k: int):
        return self.link_body[0].body_frame() if k == 0 else self.joints[k - 1].frame_on_child()

    def X_link_body(self, k: int, body) -> np.ndarray:
        """Pose of ``body`` in link ``k``'s frame (the body rides on that link)."""
        frame = self.link_frame(k)
        if frame.index() == body.body_frame().index():
            return _EYE.copy()
        return self.plant.CalcRelativeTransform(self.context, frame,
                                                body.body_frame()).GetAsMatrix4()

    def parent_pose(self, i: int) -> np.ndarray:
        """F_i: pose of joint ``i``'s frame (0-based) in link ``i``'s (the previous) frame."""
        joint = self.joints[i]
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4()
        X_L_P = self.X_link_body(i, joint.parent_body())
        return _compose(X_L_P, X_PF)

    def axis(self, i: int) -> tuple[int, np.ndarray]:
        joint = self.joints[i]
        if isinstance(joint, RevoluteJoint):
            return REVOLUTE, np.asarray(joint.revolute_axis(), dtype=float)
        return PRISMATIC, np.asarray(joint.translation_axis(), dtype=float)

    def bodies_by_link(self) -> tuple[tuple[str, ...], ...]:
        names: list[list[str]] = [[] for _ in self.link_body]
        for index, k in self.link_of.items():
            names[k].append(self.plant.get_body(BodyIndex(index)).name())
        return tuple(tuple(n) for n in names)


def collision_spheres(chain: Chain, inspector, base: bool = False
                      ) -> tuple[list, list, list, list]:
    """Spheres covering the collision geometry of the moving links (or, with ``base``, of
    the bodies welded to the base, leaving out a shape that cannot be covered): (link, centre
    in the link frame, radius, body name)."""
    links, centers, radii, bodies = [], [], [], []
    for index in chain.plant.GetBodyIndices(chain.arm):
        k = chain.link_of[int(index)]
        body = chain.plant.get_body(index)
        if (k == 0) != base:
            continue
        X_LB = chain.X_link_body(k, body)
        for geometry in chain.plant.GetCollisionGeometriesForBody(body):
            X_BG = inspector.GetPoseInFrame(geometry).GetAsMatrix4()
            X = X_BG if np.array_equal(X_LB, _EYE) else X_LB @ X_BG
            try:
                spheres = shape_spheres(inspector.GetShape(geometry), X)
            except (ValueError, RuntimeError):
                if not base:
                    raise
                continue  # the base only partners the self-collision term: a shape left out
            for center, radius in spheres:
                links.append(k)
                centers.append(center)
                radii.append(radius)
                bodies.append(body.name())
    return links, centers, radii, bodies


def read_kinematics(robot: RobotConfig) -> ArmKinematics:
    """The numpy kinematic model and CHOMP's spheres of ``robot``, from its Drake plant."""
    diagram, arm = build_robot_diagram(None, robot)
    plant = diagram.plant()
    chain = Chain(plant, arm, robot)
    n = len(chain.joints)
    kinds, axes = zip(*(chain.axis(i) for i in range(n))) if n else ((), ())
    X_W_L0 = plant.CalcRelativeTransform(chain.context, plant.world_frame(),
                                         chain.link_frame(0)).GetAsMatrix4()
    tool = tool_frame(plant, arm, robot)
    X_Ln_T = plant.CalcRelativeTransform(chain.context, chain.link_frame(n), tool).GetAsMatrix4()
    source, source_diagram = ((chain, diagram) if robot.collision_spheres is None
                              else _spherized(robot, chain))
    inspector = source_diagram.scene_graph().model_inspector()
    links, centers, radii, bodies = collision_spheres(source, inspector)
    _, base_centers, base_radii, base_bodies = collision_spheres(source, inspector, base=True)
    if not links:
        raise ConfigError(("robot", "model"), "the moving links have no collision geometry")
    return ArmKinematics(
        X_W_L0=X_W_L0,
        joint_parent_poses=np.array([chain.parent_pose(i) for i in range(n)]),
        X_L7_T=X_Ln_T,
        q_lower=np.asarray(plant.GetPositionLowerLimits(), dtype=float),
        q_upper=np.asarray(plant.GetPositionUpperLimits(), dtype=float),
        sphere_link=np.array(links, dtype=int),
        sphere_center_L=np.array(centers),
        sphere_radius=np.array(radii),
        joint_axes=np.array(axes) if n else np.zeros((0, 3)),
        joint_kinds=np.array(kinds, dtype=int),
        joint_names=tuple(j.name() for j in chain.joints),
        link_bodies=chain.bodies_by_link(),
        sphere_body=tuple(bodies),
        base_sphere_center_L0=np.array(base_centers).reshape(-1, 3),
        base_sphere_radius=np.array(base_radii, dtype=float),
        base_sphere_body=tuple(base_bodies),
    )


def _spherized(robot: RobotConfig, chain: Chain):
    """The spherized model's chain (its links are the main chain's, by body name) and its
    diagram."""
    other = robot.model_copy(update={"model": robot.collision_spheres, "collision_spheres": None,
                                     "srdf": None})
    try:
        diagram, arm = build_robot_diagram(None, other)
    except ConfigError as error:  # about the spherized model's file, not the robot's model
        if error.loc != ("robot", "model"):
            raise
        raise ConfigError(("robot", "collision_spheres"), str(error)) from None
    twin = Chain(diagram.plant(), arm, other)
    if [j.name() for j in twin.joints] != [j.name() for j in chain.joints] or not all(
            np.allclose(twin.parent_pose(i), chain.parent_pose(i), atol=1e-9)
            for i in range(len(chain.joints))):
        raise ConfigError(("robot", "collision_spheres"), f"{robot.collision_spheres}: its "
                          "joints or their poses differ from the robot model's")
    return twin, diagram


__all__ = ["Chain", "collision_spheres", "read_kinematics"]
