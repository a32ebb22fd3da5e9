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
* :func:`room_captured`: the share of that room a method takes, (fixed − method) /
  (fixed − oracle) in mean best cost at every k, with a paired bootstrap CI.

Group-resampled intervals (a cluster bootstrap over scene families or maps) are computed only
with at least :data:`MIN_GROUPS` groups: over fewer, the resampled groups are too few for a
percentile interval to mean anything.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from toolbox import conseqopt as co

METRICS = ("value", "failed", "best_cost")
"""Per-slot metrics compared (``failed`` is reported as failure counts, ``failures``)."""
MIN_GROUPS = 10
"""Fewest environment groups over which a CI that resamples whole groups is computed."""
MIN_ROOM = 1e-9
"""Smallest relative room (fixed − oracle) / fixed in which a captured share is defined."""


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
        if groups is not None and len(np.unique(groups[rows])) >= MIN_GROUPS:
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


def room_captured(best_cost: Mapping[str, np.ndarray], fixed: str, oracle: np.ndarray,
                  confidence: float, resamples: int) -> dict:
    """The share of the oracle's advantage over the fixed list that each method captures.

    ``best_cost`` maps a method to its per-environment best cost after k slots
    ``(n_env, K)``; ``oracle`` is the per-environment oracle's ``(n_env, K)``. At every k the
    share is ``(F − M) / (F − O)`` of the mean costs (1 = all the room, 0 = none, negative =
    worse than the fixed list), with a percentile CI from resampling environments (paired:
    the same resample for the three). ``None`` where the oracle is not cheaper than the fixed
    list (no room to capture).
    """
    base = np.asarray(best_cost[fixed], dtype=float)
    oracle = np.asarray(oracle, dtype=float)
    n = base.shape[0]
    idx = np.random.default_rng(0).integers(0, n, size=(resamples, n))
    tail = (1 - confidence) / 2 * 100
    room = base.mean(axis=0) - oracle.mean(axis=0)
    defined = room > MIN_ROOM * np.maximum(np.abs(base.mean(axis=0)), 1.0)
    boot_room = base[idx].mean(axis=1) - oracle[idx].mean(axis=1)
    out = {"oracle_gain_percent": [float(100 * r / f) if f else 0.0
                                   for r, f in zip(room, base.mean(axis=0))],
           "methods": {}}
    for name, cost in best_cost.items():
        if name == fixed:
            continue
        cost = np.asarray(cost, dtype=float)
        gain = base.mean(axis=0) - cost.mean(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(defined, gain / room, np.nan)
            boot = (base[idx].mean(axis=1) - cost[idx].mean(axis=1)) / boot_room
        low, high = np.full(share.shape, np.nan), np.full(share.shape, np.nan)
        finite = np.where(np.isfinite(boot), boot, np.nan)[:, defined]
        if finite.size:
            low[defined], high[defined] = np.nanpercentile(finite, [tail, 100 - tail], axis=0)
        out["methods"][name] = {key: [float(v) if ok else None for v, ok in zip(values, defined)]
                                for key, values in (("mean", share), ("low", low), ("high", high))}
    return out
