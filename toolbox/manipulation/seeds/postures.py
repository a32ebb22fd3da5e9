"""The left- and right-arm posture waypoints of the seed library, computed for any arm.

The paper's seeds pass through a "left arm" or a "right arm" configuration. For the shipped
iiwa14 these are fixed constants (:data:`toolbox.manipulation.seeds.library.LEFT_POSTURE`); for
another arm :func:`computed_postures` finds them the same way those were found: the
configuration closest to a reference posture (joint-space least squares, the hand kept near
the reference's hand) whose elbow sits a set distance to the left (right) of the vertical
shoulder–wrist plane, within the joint limits. The distance is a fraction of the
shoulder–wrist distance at the reference (the iiwa14's constants have 0.2 m at 0.48 m: 0.42).

The solve is deterministic (SLSQP from the reference, nudged the same way every time), so a
scenario's seeds are the same on every machine. An arm with fewer than six joints has no
elbow in this sense: it names its postures or uses direct seeds.
"""

from __future__ import annotations

import numpy as np

from toolbox.domain import ConfigError
from toolbox.manipulation.robot.kinematics import elbow_offset_m
from toolbox.manipulation.seeds.library import POSTURE_REFERENCE_YAW

ELBOW_FRACTION = 0.42
"""Elbow offset from the shoulder–wrist plane, as a fraction of the shoulder–wrist distance."""
HAND_WEIGHT = 10.0
"""Weight (1/m²) of the hand's displacement against the joints' (1/rad²) in the least squares."""
LIMIT_MARGIN_RAD = 0.05


def _shoulder_wrist_m(kin, q: np.ndarray) -> float:
    poses = kin.link_poses(q[None])[0]
    return float(np.linalg.norm(poses[6, :3, 3] - poses[2, :3, 3]))


def computed_postures(kin, q_reference: np.ndarray, sides=("left", "right")
                      ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(left, right) posture waypoints for ``kin``'s arm near ``q_reference`` (None for a side
    not in ``sides``).

    Raises ``ValueError`` (with what to write instead) when the arm has fewer than six
    joints, the reference's shoulder–wrist plane is undefined (the arm points straight up)
    or no posture within the limits reaches the elbow offset.
    """
    from scipy.optimize import minimize

    q_ref = np.asarray(q_reference, dtype=float)
    if kin.n_joints < 6:
        raise ValueError(f"the arm has {kin.n_joints} joints: left/right postures need an "
                         "elbow (6 joints or more)")
    sw = _shoulder_wrist_m(kin, q_ref)
    poses = kin.link_poses(q_ref[None])[0]
    if np.linalg.norm(np.cross([0.0, 0.0, 1.0], poses[6, :3, 3] - poses[2, :3, 3])) < 1e-3:
        raise ValueError("at the reference posture the arm's shoulder-wrist line is vertical, "
                         "so left and right are undefined")
    hand = kin.tool_positions(q_ref[None])[0]
    lo, hi = kin.q_lower + LIMIT_MARGIN_RAD, kin.q_upper - LIMIT_MARGIN_RAD
    start = np.clip(q_ref, lo, hi)

    def cost(q):
        dq = q - q_ref
        dp = kin.tool_positions(q[None])[0] - hand
        return float(dq @ dq + HAND_WEIGHT * dp @ dp)

    out = []
    for name, side in (("left", 1.0), ("right", -1.0)):
        if name not in sides:
            out.append(None)
            continue
        target = side * ELBOW_FRACTION * sw
        nudge = np.zeros_like(start)
        nudge[0::2] = -0.1 * side  # break the symmetry of a planar reference, the same way each time
        x0 = np.clip(start + nudge, lo, hi)
        result = minimize(cost, x0, method="SLSQP", bounds=list(zip(lo, hi)),
                          constraints=[{"type": "eq", "fun": lambda q, t=target: elbow_offset_m(kin, q) - t}],
                          options={"maxiter": 200, "ftol": 1e-10})
        q = np.clip(result.x, lo, hi)
        if abs(elbow_offset_m(kin, q) - target) > 5e-3:
            raise ValueError(f"no posture within the joint limits puts the elbow {abs(target):.2f} m "
                             f"to the {'left' if side > 0 else 'right'} of the shoulder-wrist plane")
        out.append(q)
    return out[0], out[1]


def seed_postures(config, kin) -> tuple | None:
    """The (left, right) posture waypoints of the seeds; None = the shipped iiwa14's. A
    posture another robot does not name is computed for it (:func:`computed_postures`) near its
    ``start_q_rad`` when the scenario sets one, else near the middle of its joint ranges."""
    seeds, n_joints = config.seeds, kin.n_joints
    if len(config.start_q_rad) != n_joints:
        raise ConfigError(("start_q_rad",), f"has {len(config.start_q_rad)} values; the robot "
                          f"plans {n_joints} joints")
    if seeds.left_posture_rad is None and seeds.right_posture_rad is None and (
            config.robot.is_default()):
        return None
    named = {"left": seeds.left_posture_rad, "right": seeds.right_posture_rad}
    for side, value in named.items():
        if value is not None and len(value) != n_joints:
            raise ConfigError(("seeds", f"{side}_posture_rad"), f"has {len(value)} values; the "
                              f"robot plans {n_joints} joints")
    wanted = {"left": seeds.n_left, "right": seeds.n_right}
    computed = {}
    needed = [side for side in named if named[side] is None and wanted[side] > 0]
    if needed:
        from toolbox.manipulation.robot.config import DEFAULT_START_Q

        # by value, not by which fields were written: a worker re-validates the config from JSON
        reference = (0.5 * (kin.q_lower + kin.q_upper) if tuple(config.start_q_rad) ==
                     DEFAULT_START_Q and not config.robot.is_default()
                     else np.asarray(config.start_q_rad, dtype=float))
        for side in needed:
            try:
                posture = computed_postures(kin, reference, (side,))[side == "right"]
            except ValueError as error:
                raise ConfigError(("seeds", f"n_{side}"), f"{wanted[side]} seeds pass through "
                                  f"the {side} posture, which cannot be computed for this robot "
                                  f"({error}): give seeds.{side}_posture_rad or set n_{side}: 0 "
                                  "(n_direct seeds need no posture)") from None
            if config.seeds.turn_postures_with_start:  # found at the reference's yaw: stored
                posture[0] -= reference[0] - POSTURE_REFERENCE_YAW  # at the seeds' turning yaw
            computed[side] = posture
    return tuple(np.asarray(named[side], dtype=float) if named[side] is not None
                 else computed.get(side) for side in ("left", "right"))


__all__ = ["ELBOW_FRACTION", "computed_postures", "seed_postures"]
