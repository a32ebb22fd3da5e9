"""The rover loop: cost the candidate paths, drive the cheapest for a while, repeat.

Every step a chooser returns the candidate path indices (a method's first N, or the whole
library for the oracle); the rover costs them from its pose, follows the cheapest for
``execute_fraction`` of its length and replans. A path that enters the goal disc within the
driven part ends the run there (its cost is charged only up to the crossing). The traversal
cost is the cost map integrated along the driven samples. A run that hits the step limit, or
whose candidates are all lethal, is a failure charged what it drove plus
``run_cost_to_go_factor`` (>= 1) times the cost-to-go from where it stopped: failures are data,
never dropped. That is the run's own charge; a study's closed loop then charges every failure
of a start/goal pair the worst outcome of that pair over all methods, so that failing never
costs less than finishing (:func:`toolbox.closed_loop.charge_failures`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from toolbox.navigation.config import FailurePenaltyConfig, RoverConfig
from toolbox.navigation.library import GoalField, PathCoster

Chooser = Callable[[np.ndarray, int], np.ndarray]
"""(pose, step) -> candidate path indices, in the method's order."""


@dataclass
class RunResult:
    success: bool
    status: str
    """"goal", "step_limit" or "stuck" (every candidate lethal)."""
    steps: int
    driven_cost: float
    traversal_cost: float
    """``driven_cost`` for a success; plus the scaled remaining cost-to-go for a failure (its
    own charge, before :func:`toolbox.closed_loop.charge_failures`)."""
    remaining_cost_to_go: float
    poses: np.ndarray
    """(steps + 1, 3) pose before each step and the final pose."""
    driven_points_m: np.ndarray
    """(K, 2) every driven sample, starting at the start."""
    chosen: list[int] = field(default_factory=list)
    """The library index followed at each step."""


def run_rover(coster: PathCoster, goal: GoalField, start_pose: np.ndarray, choose: Chooser,
              rover: RoverConfig, penalty: FailurePenaltyConfig) -> RunResult:
    library = coster.library
    drive_samples = max(1, int(round(rover.execute_fraction * library.n_steps)))
    pose = np.asarray(start_pose, dtype=float).copy()
    poses = [pose.copy()]
    points = [pose[:2].copy()]
    chosen: list[int] = []
    driven = 0.0
    status = "step_limit"
    for step in range(rover.max_steps):
        if np.hypot(*(pose[:2] - goal.goal_xy_m)) <= goal.radius_m:
            status = "goal"
            break
        candidates = np.asarray(choose(pose, step), dtype=np.intp)
        costs = coster.cost(pose, goal, candidates)
        if costs.lethal.all():
            status = "stuck"
            break
        best = int(np.argmin(costs.cost))
        k = drive_samples
        hit = int(costs.goal_sample[best])
        if 0 < hit <= k:
            k = hit
        driven += float(costs.step_costs[best, :k].sum())
        path_index = int(candidates[best])
        chosen.append(path_index)
        points.extend(costs.points_m[best, 1:k + 1])
        heading = pose[2] + library.headings_rad[path_index, k]
        pose = np.array([*costs.points_m[best, k], np.arctan2(np.sin(heading), np.cos(heading))])
        poses.append(pose.copy())
        if 0 < hit <= k:
            status = "goal"
            break
    else:
        if np.hypot(*(pose[:2] - goal.goal_xy_m)) <= goal.radius_m:
            status = "goal"
    success = status == "goal"
    remaining = 0.0 if success else coster.cost_to_go_at(goal, pose[:2])
    if not np.isfinite(remaining):  # stopped in a pocket cut off from the goal
        finite = goal.cost_to_go[np.isfinite(goal.cost_to_go)]
        remaining = float(finite.max())
    traversal = driven if success else driven + penalty.run_cost_to_go_factor * remaining
    return RunResult(success=success, status=status, steps=len(chosen), driven_cost=driven,
                     traversal_cost=traversal, remaining_cost_to_go=remaining,
                     poses=np.asarray(poses), driven_points_m=np.asarray(points), chosen=chosen)
