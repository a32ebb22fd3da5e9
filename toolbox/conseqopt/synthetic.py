"""Synthetic contextual problems: one where diversity matters, one where only interactions do.

In :class:`GroupedProblem`, actions come in groups whose members fail together; which groups
work depends on the context. A group ``g`` works in an environment with context ``x`` when its
latent score ``z_g = w_g·x + noise`` exceeds the group's threshold; a member of a working group
then succeeds with probability ``member_success`` at a cost near its own base cost, and every
member of a failed group fails (cost = ``penalty``).

This is the situation the paper's manipulation study describes: seeds of one family (say,
"over the wall on the left") succeed or fail together, so listing three of them wastes two
slots when the family is blocked. :class:`toolbox.conseqopt.SortFirstSlot` then loses to
ConSeqOpt, and a fixed list (:class:`~toolbox.conseqopt.StaticGreedy`) loses to a contextual
one because the working family changes with the context.

:class:`InteractionProblem` is the case a linear learner cannot take: which action works
depends on the context only through its product with the action's own features.

The problem's structure (group directions, thresholds, action descriptors and costs) is
drawn once from ``problem_seed``; environments are drawn from their own generator, so train
and test sets from different generators share one structure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm


@dataclass(frozen=True)
class SyntheticSample:
    """Environments of a :class:`GroupedProblem` or an :class:`InteractionProblem`.

    ``X`` ``(n, n_features)`` context features; ``F`` ``(n, n_actions, n_action_features)``
    per-action features (17 for a :class:`GroupedProblem`); ``costs`` ``(n, n_actions)``;
    ``success`` bool ``(n, n_actions)``.
    """

    X: np.ndarray
    F: np.ndarray
    costs: np.ndarray
    success: np.ndarray


class GroupedProblem:
    """Groups of actions that fail together, with context-dependent working groups.

    Parameters
    ----------
    n_actions : int, default 30
    n_groups : int, default 6
    n_features : int, default 17
        Context dimension; per-action features always have 17 columns (4 group descriptor,
        3 noisy readings of the explainable part of the group's score, 1 base-cost estimate, 9 context).
    penalty : float, default 40.0
        Cost of a failure (the paper's 40 s).
    member_success : float, default 0.95
    score_noise : float, default 0.7
        Noise on the latent group scores: what the features cannot explain.
    problem_seed : int, default 0
    """

    N_ACTION_FEATURES = 17

    def __init__(self, n_actions: int = 30, n_groups: int = 6, n_features: int = 17,
                 penalty: float = 40.0, member_success: float = 0.95, score_noise: float = 0.7,
                 problem_seed: int = 0):
        if not 1 <= n_groups <= n_actions:
            raise ValueError(f"'n_groups' must be in [1, n_actions={n_actions}]. Got {n_groups}.")
        if n_features < 9:
            raise ValueError(f"'n_features' must be >= 9. Got {n_features}.")
        self.n_actions, self.n_groups, self.n_features = n_actions, n_groups, n_features
        self.penalty, self.member_success, self.score_noise = penalty, member_success, score_noise
        rng = np.random.default_rng(problem_seed)
        self.groups = np.arange(n_actions) % n_groups
        directions = rng.normal(size=(n_groups, n_features))
        self.directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        # Base rates from ~55% for group 0 down to ~30%: one family is usually best.
        rates = np.linspace(0.55, 0.30, n_groups)
        self.thresholds = norm.ppf(1 - rates) * np.sqrt(1 + score_noise**2)
        self.group_embedding = rng.normal(size=(n_groups, 4))
        self.action_embedding = self.group_embedding[self.groups] + 0.1 * rng.normal(
            size=(n_actions, 4)
        )
        self.base_cost = rng.uniform(3.0, 12.0, size=n_actions)

    def sample(self, n_environments: int, random_state=None) -> SyntheticSample:
        rng = np.random.default_rng(random_state)
        n, A = n_environments, self.n_actions
        X = rng.normal(size=(n, self.n_features))
        signal = X @ self.directions.T
        z = signal + self.score_noise * rng.normal(size=(n, self.n_groups))
        works = z > self.thresholds
        success = works[:, self.groups] & (rng.random((n, A)) < self.member_success)
        run_cost = self.base_cost + np.abs(rng.normal(size=(n, A)))
        costs = np.where(success, run_cost, self.penalty)
        readings = signal[:, self.groups][:, :, None] + 0.3 * rng.normal(size=(n, A, 3))
        cost_estimate = self.base_cost + 0.5 * rng.normal(size=(n, A))
        F = np.concatenate(
            [
                np.broadcast_to(self.action_embedding, (n, A, 4)),
                readings,
                cost_estimate[:, :, None],
                np.broadcast_to(X[:, None, :9], (n, A, 9)),
            ],
            axis=2,
        )
        return SyntheticSample(X=X, F=F, costs=costs, success=success)


class InteractionProblem:
    """Actions that work when one context feature points their way: the context matters only
    through its product with the action.

    Action ``a`` watches context feature ``k = a % n_keys`` in direction ``s = +1`` (even
    ``a // n_keys``) or ``-1``; it works in an environment when ``s * x_k > threshold``, then
    succeeds with probability ``member_success`` at a cost near its base cost (a failure costs
    ``penalty``). Per-action features are the action's code (one-hot of ``(k, s)``,
    ``2 n_keys`` columns) followed by the context: a linear score ``w·F_a`` adds the same
    ``w·x`` to every action of an environment, so it ranks them as a fixed list does, while a
    tree splits on the code and then on ``x_k``. Context-only learners (Algorithm 1) see ``X``,
    in which each action's success is monotone: a linear model suits them.

    Parameters
    ----------
    n_actions : int, default 30
    n_keys : int, default 4
        Context features that decide which actions work.
    n_features : int, default 20
        Per-action features: ``2 n_keys`` code columns and ``n_features - 2 n_keys`` context
        features (the first ``n_keys`` of them decide).
    threshold : float, default 0.3
    member_success : float, default 0.9
    penalty : float, default 40.0
    problem_seed : int, default 0
        Draws the actions' base costs.
    """

    def __init__(self, n_actions: int = 30, n_keys: int = 4, n_features: int = 20,
                 threshold: float = 0.3, member_success: float = 0.9, penalty: float = 40.0,
                 problem_seed: int = 0):
        if n_features < 3 * n_keys:
            raise ValueError(f"'n_features' must be >= 3 * n_keys = {3 * n_keys} (the code and "
                             f"the deciding context features). Got {n_features}.")
        self.n_actions, self.n_keys, self.n_features = n_actions, n_keys, n_features
        self.threshold, self.member_success, self.penalty = threshold, member_success, penalty
        self.keys = np.arange(n_actions) % n_keys
        self.signs = np.where((np.arange(n_actions) // n_keys) % 2 == 0, 1.0, -1.0)
        self.code = np.zeros((n_actions, 2 * n_keys))
        self.code[np.arange(n_actions), 2 * self.keys + (self.signs > 0)] = 1.0
        self.base_cost = np.random.default_rng(problem_seed).uniform(3.0, 12.0, size=n_actions)

    def sample(self, n_environments: int, random_state=None) -> SyntheticSample:
        rng = np.random.default_rng(random_state)
        n, A = n_environments, self.n_actions
        X = rng.normal(size=(n, self.n_features - 2 * self.n_keys))
        works = self.signs * X[:, self.keys] > self.threshold
        success = works & (rng.random((n, A)) < self.member_success)
        costs = np.where(success, self.base_cost + np.abs(rng.normal(size=(n, A))), self.penalty)
        F = np.concatenate([np.broadcast_to(self.code, (n, A, 2 * self.n_keys)),
                            np.broadcast_to(X[:, None, :], (n, A, X.shape[1]))], axis=2)
        return SyntheticSample(X=X, F=F, costs=costs, success=success)
