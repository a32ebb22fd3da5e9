"""Why a configuration cannot start or end a plan in a scene: outside the joint limits, or
in collision (which bodies, how deep); and the reconciliation of values that miss a limit
only by the rounding of a file (:func:`onto_limits`)."""

from __future__ import annotations

import numpy as np

#: a joint value at most this far outside its limit (rad or m) is rounding: it is moved onto it
LIMIT_ROUNDING = 1e-5


def limit_text(name: str, value: float, lower: float, upper: float) -> str:
    """``joint = value, limits [lower, upper]`` with digits enough to tell them apart."""
    return f"{name} = {value:.9g}, limits [{lower:.9g}, {upper:.9g}]"


def onto_limits(kin, q: np.ndarray) -> tuple[np.ndarray, str | None, str | None]:
    """``q`` with values within :data:`LIMIT_ROUNDING` outside a joint limit moved onto it;
    then what was moved (the first joint and by how much, or None) and what is further out
    (the first such joint, or None)."""
    q = np.asarray(q, dtype=float)
    below, above = kin.q_lower - q, q - kin.q_upper
    excess = np.maximum(below, above)
    far = np.flatnonzero(excess > LIMIT_ROUNDING)
    if far.size:
        j = int(far[0])
        return q, None, (limit_text(kin.joint_names[j], q[j], kin.q_lower[j], kin.q_upper[j])
                         + f", {excess[j]:.3g} outside")
    near = np.flatnonzero(excess > 0)
    if not near.size:
        return q, None, None
    j = int(near[np.argmax(excess[near])])
    moved = (f"{near.size} joint value(s) within {LIMIT_ROUNDING:g} of a limit moved onto it (the largest: "
             f"{limit_text(kin.joint_names[j], q[j], kin.q_lower[j], kin.q_upper[j])})")
    return np.clip(q, kin.q_lower, kin.q_upper), moved, None


def configuration_problem(kin, model, q: np.ndarray) -> tuple[str, str] | None:
    """What is wrong with configuration ``q`` in a scene's model, or None: ("outside the joint
    limits", which joint) or ("in collision", which bodies and how deep)."""
    names = kin.joint_names
    outside = np.flatnonzero((q < kin.q_lower - 1e-9) | (q > kin.q_upper + 1e-9))
    if outside.size:
        j = int(outside[0])
        return "outside the joint limits", limit_text(names[j], q[j], kin.q_lower[j], kin.q_upper[j])
    if not model.checker.CheckConfigCollisionFree(q):
        clearance = model.checker.CalcRobotClearance(q, 0.0)
        d = np.asarray(clearance.distances())
        k = int(np.argmin(d)) if d.size else None
        other = None if k is None else model.plant.get_body(clearance.other_indices()[k])
        pair = "" if k is None else (  # an obstacle is the world's, whichever body holds it
            f"{model.plant.get_body(clearance.robot_indices()[k]).name()} and "
            f"{other.name() if other.model_instance() == model.arm else 'world'}, {1e3 * d[k]:.1f} mm")
        return "in collision", pair
    return None


