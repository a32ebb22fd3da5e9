"""How far any point of the robot's collision geometry can move when its joints move: per
link, the support points and radius of its geometry, and the bound that turns a clearance into a
certified joint-space step (the certificate's, and the reach used to keep only nearby obstacles)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box as BoxShape
from pydrake.geometry import Capsule, Convex, Cylinder, Ellipsoid, Mesh, Sphere

from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.kinematics import PRISMATIC
from toolbox.manipulation.robot.plant import DEFAULT_ROBOT, build_robot_diagram


def _support(shape, X_LG: np.ndarray) -> tuple[np.ndarray, float]:
    """Points (in link frame) and a radius whose Minkowski sum covers the shape."""
    R, p = X_LG[:3, :3], X_LG[:3, 3]
    if isinstance(shape, Sphere):
        return p[None], shape.radius()
    if isinstance(shape, (Capsule, Cylinder)):  # a cylinder lies inside the capsule of its size
        h = 0.5 * shape.length()
        return np.stack([p - h * R[:, 2], p + h * R[:, 2]]), shape.radius()
    if isinstance(shape, BoxShape):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return p + (corners * half) @ R.T, 0.0
    if isinstance(shape, (Mesh, Convex)):  # Drake checks a mesh as its convex hull
        hull = shape.GetConvexHull()
        vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        return p + vertices @ R.T, 0.0
    if isinstance(shape, Ellipsoid):
        half = np.array([shape.a(), shape.b(), shape.c()])
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return p + (corners * half) @ R.T, 0.0
    raise ValueError(f"no motion bound for collision shape {type(shape).__name__}")


@dataclass(frozen=True)
class MotionBound:
    """``R[j, k]`` (rows: joints 1..n as 0..n-1; columns: links 0..n), metres per radian (or
    per metre of a prismatic joint)."""

    R: np.ndarray  # (n, n+1)
    support: tuple[tuple[int, np.ndarray, float], ...] = ()  # (link, points in link frame, radius)

    @property
    def env(self) -> np.ndarray:
        """(n+1, n): row k gives L = row · |Δ| for link k against the environment."""
        n = self.R.shape[0]
        W = np.zeros((n + 1, n))
        for k in range(1, n + 1):
            W[k, :k] = self.R[:k, k]
        return W

    @property
    def self_pairs(self) -> np.ndarray:
        """(n+1, n+1, n): [a, b] gives L for links a < b relative to each other (symmetric)."""
        n = self.R.shape[0]
        W = np.zeros((n + 1, n + 1, n))
        for a in range(n + 1):
            for b in range(a + 1, n + 1):
                W[a, b, a:b] = self.R[a:b, b]  # joints a+1..b are columns a..b-1
                W[b, a] = W[a, b]
        return W


def _from_axis(points: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Distances of ``points`` (joint frame) from the joint's axis through the frame origin."""
    if np.array_equal(axis, [0.0, 0.0, 1.0]):
        return np.hypot(points[..., 0], points[..., 1])
    along = points @ axis
    return np.linalg.norm(points - along[..., None] * axis, axis=-1)


def arm_motion_bound(robot: RobotConfig = DEFAULT_ROBOT) -> MotionBound:
    """The arm's bound, computed once per process from its plant and kinematic chain."""
    return _motion_bound(robot.model_dump_json())


@functools.cache
def _motion_bound(robot_json: str) -> MotionBound:
    from toolbox.manipulation.robot.chain import Chain

    robot = RobotConfig.model_validate_json(robot_json)
    diagram, arm = build_robot_diagram(None, robot)
    plant = diagram.plant()
    chain = Chain(plant, arm, robot)
    inspector = diagram.scene_graph().model_inspector()
    kin = arm_kinematics(robot)
    n = kin.n_joints
    support: dict[int, list[tuple[np.ndarray, float]]] = {k: [] for k in range(n + 1)}
    for index in plant.GetBodyIndices(arm):
        body = plant.get_body(index)
        k = chain.link_of[int(index)]
        X_LB = chain.X_link_body(k, body)
        for geometry in plant.GetCollisionGeometriesForBody(body):
            X_BG = inspector.GetPoseInFrame(geometry).GetAsMatrix4()
            support[k].append(_support(inspector.GetShape(geometry), X_LB @ X_BG))
    offsets = kin.joint_parent_poses[:, :3, 3]  # offsets[i]: joint i+1's origin in link i
    prismatic = kin.joint_kinds == PRISMATIC
    # how far a prismatic joint can push its link's origin from its joint frame's
    travel = np.where(prismatic, np.maximum(np.abs(kin.q_lower), np.abs(kin.q_upper)), 0.0)
    R = np.zeros((n, n + 1))
    for k in range(1, n + 1):
        if not support[k]:
            continue
        from_axis = max(float(_from_axis(p, kin.joint_axes[k - 1]).max()) + r
                        for p, r in support[k])
        from_origin = max(float(np.linalg.norm(p, axis=1).max()) + r for p, r in support[k])
        for j in range(1, k + 1):
            if prismatic[j - 1]:
                R[j - 1, k] = 1.0  # every point moves as fast as the joint slides
                continue
            if j == k:
                R[j - 1, k] = from_axis
                continue
            # o_{j+1} from axis j, then the chain o_{j+1} .. o_k, then the geometry around o_k
            chain_length = float(_from_axis(offsets[j], kin.joint_axes[j - 1])) + sum(
                float(np.linalg.norm(offsets[i])) for i in range(j + 1, k))
            chain_length += float(travel[j:k].sum())
            R[j - 1, k] = chain_length + from_origin
    return MotionBound(R, tuple((k, p, r) for k, items in support.items() for p, r in items))


