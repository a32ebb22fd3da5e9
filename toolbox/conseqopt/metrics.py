"""Per-slot curves of predicted lists, regret, and bootstrap confidence intervals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.conseqopt._validation import check_lists, check_outcomes
from toolbox.conseqopt.objectives import Objective, default_objective

__all__ = ["SlotCurves", "slot_curves", "bootstrap_ci", "paired_difference_ci", "summarize"]


@dataclass(frozen=True)
class SlotCurves:
    """Per-environment metrics after the first ``k`` slots, ``k = 1..K`` (column ``k-1``).

    ``value``: objective ``f`` of the first k actions. ``best_cost``: smallest cost among
    them (cost outcomes only). ``failed``: no success among them (when success flags are
    known). ``regret``: best available marginal gain at slot k minus the one achieved.
    """

    value: np.ndarray
    regret: np.ndarray
    best_cost: np.ndarray | None = None
    failed: np.ndarray | None = None

    def as_dict(self) -> dict[str, np.ndarray]:
        out = {"value": self.value, "regret": self.regret}
        if self.best_cost is not None:
            out["best_cost"] = self.best_cost
        if self.failed is not None:
            out["failed"] = self.failed
        return out


def slot_curves(lists, outcomes, objective: Objective | None = None, success=None) -> SlotCurves:
    """Evaluate predicted ``lists`` ``(n_env, K)`` against true ``outcomes`` ``(n_env, n_actions)``.

    ``success`` (bool, same shape as ``outcomes``) gives the failure curve; for boolean
    outcomes it defaults to the outcomes themselves. Pass an objective *prepared* on the
    training data (``learner.objective_``) so that every method is scored alike.
    """
    outcomes = check_outcomes(outcomes)
    lists = check_lists(lists, outcomes.shape)
    objective = objective or default_objective(outcomes).prepare(outcomes)
    rows = np.arange(outcomes.shape[0])
    value = objective.curve(outcomes, lists)
    regret = np.empty_like(value)
    previous = np.zeros(outcomes.shape[0])
    for k in range(lists.shape[1]):
        best_gain = objective.marginal_gains(outcomes, lists[:, :k]).max(axis=1)
        regret[:, k] = best_gain - (value[:, k] - previous)
        previous = value[:, k]
    best_cost = None
    if outcomes.dtype != bool:
        best_cost = np.minimum.accumulate(outcomes[rows[:, None], lists], axis=1)
    if success is None and outcomes.dtype == bool:
        success = outcomes
    failed = None
    if success is not None:
        success = np.asarray(success, dtype=bool)
        if success.shape != outcomes.shape:
            raise ValueError(
                f"'success' must have the shape of 'outcomes' {outcomes.shape}. Got "
                f"{success.shape} instead."
            )
        failed = ~np.logical_or.accumulate(success[rows[:, None], lists], axis=1)
    return SlotCurves(value=value, regret=np.maximum(regret, 0.0), best_cost=best_cost,
                      failed=failed)


def _resample_means(values: np.ndarray, n_resamples: int, random_state) -> np.ndarray:
    rng = np.random.default_rng(random_state)
    idx = rng.integers(0, values.shape[0], size=(n_resamples, values.shape[0]))
    return values[idx].mean(axis=1)


def bootstrap_ci(values, confidence: float = 0.95, n_resamples: int = 2000,
                 random_state=0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and percentile-bootstrap CI of the mean over environments (axis 0).

    ``values`` has shape ``(n_env,)`` or ``(n_env, K)``; returns ``(mean, low, high)`` each
    of shape ``()`` or ``(K,)``.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim not in (1, 2) or values.shape[0] < 1:
        raise ValueError(f"'values' must have shape (n_env,) or (n_env, K). Got {values.shape}.")
    if not 0 < confidence < 1:
        raise ValueError(f"'confidence' must be in (0, 1). Got {confidence!r} instead.")
    means = _resample_means(values, n_resamples, random_state)
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail], axis=0)
    return values.mean(axis=0), low, high


def paired_difference_ci(a, b, confidence: float = 0.95, n_resamples: int = 2000,
                         random_state=0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean of ``a - b`` over the same environments with a paired bootstrap CI."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"'a' and 'b' must have the same shape. Got {a.shape} and {b.shape}.")
    return bootstrap_ci(a - b, confidence, n_resamples, random_state)


def summarize(curves: SlotCurves, confidence: float = 0.95, n_resamples: int = 2000,
              random_state=0) -> dict[str, dict[str, list[float]]]:
    """Per metric: mean and CI per slot (``failed`` also as counts), as plain lists."""
    out: dict[str, dict[str, list[float]]] = {}
    for name, values in curves.as_dict().items():
        mean, low, high = bootstrap_ci(values, confidence, n_resamples, random_state)
        out[name] = {"mean": mean.tolist(), "low": low.tolist(), "high": high.tolist()}
        if name == "failed":
            n = values.shape[0]
            out["failures"] = {k: [float(v) * n for v in out[name][k]] for k in out[name]}
    return out
