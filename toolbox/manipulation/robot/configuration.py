"""Why a configuration cannot start or end a plan in a scene: outside the joint limits, or
in collision (which bodies, how deep)."""

from __future__ import annotations

import numpy as np


def configuration_problem(kin, model, q: np.ndarray) -> tuple[str, str] | None:
    """What is wrong with configuration ``q`` in a scene's model, or None: ("outside the joint
    limits", which joint) or ("in collision", which bodies and how deep)."""
    names = kin.joint_names
    outside = np.flatnonzero((q < kin.q_lower - 1e-9) | (q > kin.q_upper + 1e-9))
    if outside.size:
        j = int(outside[0])
        return "outside the joint limits", (f"{names[j]} = {q[j]:.4g}, limits "
                                            f"[{kin.q_lower[j]:.4g}, {kin.q_upper[j]:.4g}]")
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


