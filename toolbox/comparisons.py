"""The bar every learned method is measured against, and the room context leaves.

* :func:`versus_fixed_list`: every method against the best fixed list learned from the same
  training data (static greedy), paired per test environment, at every k, with bootstrap CIs;
  overall, per environment group (scene family, map) and, when groups exist, with CIs that
  resample whole groups (a cluster bootstrap), since environments of one group are not
  independent.
* :func:`context_headroom`: how much a list that depends on the environment could gain over
  the fixed list at all: the per-environment oracle, and a context-cluster oracle (one greedy
  list per k-means cluster of the training contexts, applied to held-out environments by
  their nearest cluster). A learned method cannot beat the fixed list by more than this.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from toolbox import conseqopt as co

METRICS = ("value", "failed", "best_cost")
"""Per-slot metrics compared (``failed`` is reported as failure counts, ``failures``)."""


def _ci(values: np.ndarray, confidence: float, resamples: int, scale: float = 1.0) -> dict:
    mean, low, high = co.bootstrap_ci(values, confidence, resamples, random_state=0)
    return {"mean": (scale * np.atleast_1d(mean)).tolist(), "low": (scale * np.atleast_1d(low)).tolist(),
            "high": (scale * np.atleast_1d(high)).tolist()}


def _group_ci(values: np.ndarray, groups: np.ndarray, confidence: float, resamples: int,
              scale: float = 1.0) -> dict:
    """Mean over environments with a CI that resamples whole groups."""
    names = np.unique(groups)
    sums = np.stack([values[groups == g].sum(axis=0) for g in names])
    counts = np.array([(groups == g).sum() for g in names], dtype=float)
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(names), size=(resamples, len(names)))
    boot = sums[idx].sum(axis=1) / counts[idx].sum(axis=1)[:, None] if sums.ndim == 2 else \
        sums[idx].sum(axis=1) / counts[idx].sum(axis=1)
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(boot, [tail, 100 - tail], axis=0)
    mean = values.mean(axis=0)
    return {"mean": (scale * np.atleast_1d(mean)).tolist(), "low": (scale * np.atleast_1d(low)).tolist(),
            "high": (scale * np.atleast_1d(high)).tolist()}


def _metrics(curves: co.SlotCurves) -> dict[str, np.ndarray]:
    out = {}
    for name in METRICS:
        values = getattr(curves, name)
        if values is not None:
            out[name] = np.asarray(values, dtype=float)
    return out


def _differences(a: dict[str, np.ndarray], b: dict[str, np.ndarray], rows: np.ndarray,
                 groups: np.ndarray | None, confidence: float, resamples: int) -> dict:
    out = {}
    n = int(rows.sum())
    for name in a:
        diff = a[name][rows] - b[name][rows]
        key, scale = ("failures", float(n)) if name == "failed" else (name, 1.0)
        out[key] = _ci(diff, confidence, resamples, scale)
        if groups is not None and len(np.unique(groups[rows])) > 1:
            out[key]["groups_resampled"] = _group_ci(diff, groups[rows], confidence, resamples, scale)
    return out


def versus_fixed_list(curves: Mapping[str, co.SlotCurves], fixed: str, groups: np.ndarray | None,
                      confidence: float, resamples: int) -> dict:
    """Per method (not the fixed list itself): method minus fixed list, per slot, paired.

    Lower is better for ``failures`` and ``best_cost``, higher for ``value``. ``by_group``
    holds the same per environment group.
    """
    base = _metrics(curves[fixed])
    n = next(iter(base.values())).shape[0]
    everyone = np.ones(n, dtype=bool)
    out = {"fixed_list": fixed, "methods": {}}
    for name, c in curves.items():
        if name == fixed:
            continue
        mine = _metrics(c)
        entry = _differences(mine, base, everyone, groups, confidence, resamples)
        if groups is not None:
            entry["by_group"] = {
                str(g): {"environments": int((groups == g).sum()),
                         **_differences(mine, base, groups == g, None, confidence, resamples)}
                for g in np.unique(groups)}
        out["methods"][name] = entry
    return out


def _cluster_lists(X_train: np.ndarray, outcomes_train: np.ndarray, X_test: np.ndarray,
                   objective, n_slots: int, n_clusters: int) -> np.ndarray:
    """One greedy list per k-means cluster of the (standardized) training contexts."""
    from sklearn.cluster import KMeans

    mean, std = X_train.mean(axis=0), X_train.std(axis=0)
    std[std == 0] = 1.0
    model = KMeans(n_clusters=n_clusters, n_init=4, random_state=0).fit((X_train - mean) / std)
    labels_test = model.predict((X_test - mean) / std)
    lists = np.empty((X_test.shape[0], n_slots), dtype=np.intp)
    for c in range(n_clusters):
        members = outcomes_train[model.labels_ == c]
        if members.shape[0] == 0:
            members = outcomes_train
        order = _static_order(members, objective, n_slots)
        lists[labels_test == c] = order
    return lists


def _static_order(outcomes: np.ndarray, objective, n_slots: int) -> np.ndarray:
    """Greedy on the mean marginal gain over ``outcomes`` (the static greedy list)."""
    return co.StaticGreedy(n_slots=n_slots, objective=objective).fit(
        np.zeros((outcomes.shape[0], 0)), outcomes).order_


def context_headroom(X_train: np.ndarray, outcomes_train: np.ndarray, X_test: np.ndarray,
                     outcomes_test: np.ndarray, success_test: np.ndarray, objective, n_slots: int,
                     confidence: float, resamples: int, cluster_counts=(2, 4, 8)) -> dict:
    """The fixed list, the per-environment oracle and context-cluster oracles on held-out
    environments (library actions only): per-slot value, failures and best cost."""
    fixed = np.tile(_static_order(outcomes_train, objective, n_slots), (outcomes_test.shape[0], 1))
    candidates = {"best fixed list": fixed,
                  "per-environment oracle": objective.greedy(outcomes_test, n_slots)}
    for k in cluster_counts:
        if k < X_train.shape[0]:
            candidates[f"{k} context clusters"] = _cluster_lists(
                X_train, outcomes_train, X_test, objective, n_slots, k)
    out = {}
    for name, lists in candidates.items():
        curves = co.slot_curves(lists, outcomes_test, objective, success_test)
        entry = {}
        for metric, values in _metrics(curves).items():
            key, scale = ("failures", float(values.shape[0])) if metric == "failed" else (metric, 1.0)
            entry[key] = _ci(values, confidence, resamples, scale)
        out[name] = entry
    fixed_cost = out["best fixed list"].get("best_cost", {}).get("mean")
    oracle_cost = out["per-environment oracle"].get("best_cost", {}).get("mean")
    if fixed_cost and oracle_cost:
        out["oracle_gain_percent"] = [100 * (f - o) / f if f else 0.0
                                      for f, o in zip(fixed_cost, oracle_cost)]
    return out
