"""Driving the rover with policies: who picks the paths costed at each step, and closed-loop
runs of several policies from the same start/goal pairs, as JSON-able data.

The functions take the :class:`~toolbox.navigation.domain.NavigationDomain` they drive in
(its maps, library, features and seeds); they hold no state of their own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from toolbox.domain import Policy
from toolbox.navigation.library import GoalField
from toolbox.navigation.maps import CLOSED_RANDOM_STREAM, SPLIT_CODE, check_split, seed_sequence
from toolbox.navigation.rover import Chooser, RunResult, run_rover

BUILTIN_POLICIES = ("green_kelly", "random_order", "oracle")
"""The domain's own policies: the first N paths of the Green–Kelly order, N random paths
every step, and the whole library every step (the oracle)."""


def make_chooser(domain, name: str, policy: Policy | None, n_slots: int, split: str,
                 map_index: int, goal: GoalField, rng: np.random.Generator | None) -> Chooser:
    """The paths costed at each step by the built-in policy ``name``, or by ``policy``."""
    n_paths = domain.library.n_paths
    if name == "oracle":
        everything = np.arange(n_paths)
        return lambda pose, step: everything
    if name == "green_kelly":
        first = domain.green_kelly_order()[:n_slots]
        return lambda pose, step: first
    if name == "random_order":
        count = min(n_slots, n_paths)
        return lambda pose, step: rng.choice(n_paths, size=count, replace=False)
    if policy is None:
        raise ValueError(f"unknown policy {name!r}")
    goal_xy = goal.goal_xy_m
    # a policy that says it reads only context features (features == "X") gets no F
    wants_f = getattr(policy, "features", "F") != "X"

    def choose(pose: np.ndarray, step: int) -> np.ndarray:
        features = domain.state_features(split, map_index, pose, goal_xy, per_action=wants_f)
        order = np.asarray(policy(features, n_slots), dtype=np.intp).ravel()[:n_slots]
        if order.size == 0 or order.min() < 0 or order.max() >= n_paths:
            raise ValueError(f"policy {name!r} returned indices outside 0..{n_paths - 1} "
                             f"(or none): {order[:10]}")
        return order

    return choose


def result_json(result: RunResult, record_paths: bool) -> dict:
    """One run of one policy as JSON-able data (with the driven poses if ``record_paths``)."""
    out = {"traversal_cost": float(result.traversal_cost), "driven_cost": float(result.driven_cost),
           "success": bool(result.success), "status": result.status, "steps": int(result.steps),
           "remaining_cost_to_go": float(result.remaining_cost_to_go)}
    if record_paths:
        out["path_m"] = np.round(result.poses[:, :2], 2).tolist()
        out["heading_rad"] = np.round(result.poses[:, 2], 3).tolist()
    return out


def drive_closed_loop(domain, split: str, indices: list[int], policies: Mapping[str, Policy],
                      n_slots: int, record_paths: bool, builtins: Sequence[str],
                      oracle_runs: dict[tuple[str, int, bool], dict]) -> dict:
    """:meth:`NavigationDomain.closed_loop <toolbox.navigation.domain.NavigationDomain.closed_loop>`;
    ``oracle_runs`` keeps the oracle's runs, which do not depend on ``n_slots``."""
    check_split(split)
    if n_slots < 1:
        raise ValueError(f"The 'n_slots' parameter must be >= 1. Got {n_slots} instead.")
    clash = sorted(set(policies) & set(BUILTIN_POLICIES))
    if clash:
        raise ValueError(f"policy names {clash} are reserved for the built-in policies "
                         f"{list(BUILTIN_POLICIES)}: rename them")
    unknown = sorted(set(builtins) - set(BUILTIN_POLICIES))
    if unknown:
        raise ValueError(f"unknown built-in policies {unknown}; choose from "
                         f"{list(BUILTIN_POLICIES)}")
    config = domain.config
    methods = list(policies) + [b for b in BUILTIN_POLICIES if b in builtins]
    runs = []
    for index in indices:
        map_index, start, goal = domain.closed_loop_pair(split, int(index))
        data = domain.maps.get(split, map_index)
        record: dict[str, Any] = {
            "index": int(index), "map_index": map_index,
            "start_pose": [float(v) for v in start],
            "goal_m": [float(v) for v in goal.goal_xy_m],
            "start_cost_to_go": data.coster.cost_to_go_at(goal, start[:2]),
            "results": {},
        }
        for name in methods:
            if name == "oracle":  # it costs the whole library: its run does not depend on N
                key = (split, int(index), record_paths)
                if key not in oracle_runs:
                    chooser = make_chooser(domain, name, None, n_slots, split, map_index, goal, None)
                    result = run_rover(data.coster, goal, start, chooser, config.rover,
                                       config.failure_penalty)
                    oracle_runs[key] = result_json(result, record_paths)
                record["results"][name] = oracle_runs[key]
                continue
            random_rng = np.random.default_rng(
                seed_sequence(domain.random_seed, CLOSED_RANDOM_STREAM, SPLIT_CODE[split], int(index)))
            chooser = make_chooser(domain, name, policies.get(name), n_slots, split, map_index,
                                   goal, random_rng)
            result = run_rover(data.coster, goal, start, chooser, config.rover,
                               config.failure_penalty)
            record["results"][name] = result_json(result, record_paths)
        runs.append(record)
    return {"split": split, "n_slots": int(n_slots), "library_size": domain.library.n_paths,
            "methods": methods, "runs": runs}
