"""One split of evaluations as arrays: the meeting point of a domain and the learners.

Columns are the library's actions in the domain's order, then its reference actions; rows
are environments. Features are stored per environment: context ``X`` and/or per-action ``F``;
a domain's secondary measures (:class:`toolbox.domain.SecondaryMeasures`) per environment and
action.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from toolbox import conseqopt as co
from toolbox.store import EnvironmentRecord

MAX_DERIVED_FEATURES = 50_000_000
"""Largest per-action feature array derived from context features (see Dataset.per_action)."""


@dataclass(frozen=True)
class Dataset:
    """One split as arrays; columns are the library's actions, then the references."""

    split: str
    action_ids: tuple[str, ...]
    n_library: int
    cost: np.ndarray
    success: np.ndarray
    time_s: np.ndarray
    status: tuple[tuple[str, ...], ...]
    X: np.ndarray | None
    F: np.ndarray | None
    info: tuple[dict, ...]
    secondary: Mapping[str, np.ndarray] = field(default_factory=dict)
    """Secondary measure name -> ``(n_env, n_columns)`` floats, NaN where not measured."""

    @property
    def n(self) -> int:
        return self.cost.shape[0]

    def library_cost(self) -> np.ndarray:
        return self.cost[:, : self.n_library]

    def library_success(self) -> np.ndarray:
        return self.success[:, : self.n_library]

    def context(self) -> np.ndarray:
        """Context features X (flattened per-action features when the domain has no X)."""
        if self.X is not None:
            return self.X
        return self.F.reshape(self.n, -1)

    def per_action(self, n_actions: int | None = None) -> np.ndarray:
        """Per-action features F of the first ``n_actions`` library actions (default all);
        built from X when the domain has no F and the library is small."""
        n_actions = self.n_library if n_actions is None else n_actions
        if self.F is not None:
            return self.F[:, :n_actions]
        size = self.n * n_actions * n_actions * (self.X.shape[1] + 1)
        if size > MAX_DERIVED_FEATURES:
            raise ValueError(
                f"this domain gives no per-action features, and deriving them from the "
                f"{self.X.shape[1]} context features for {n_actions} actions would take "
                f"{size:.2g} numbers")
        return co.context_action_features(self.X, n_actions)

    def rows(self, index: np.ndarray) -> "Dataset":
        """The environments ``index`` of this split (the same columns)."""
        index = np.asarray(index, dtype=np.intp)

        def pick(a):
            return None if a is None else a[index]

        return Dataset(split=self.split, action_ids=self.action_ids, n_library=self.n_library,
                       cost=self.cost[index], success=self.success[index], time_s=self.time_s[index],
                       status=tuple(self.status[i] for i in index), X=pick(self.X), F=pick(self.F),
                       info=tuple(self.info[i] for i in index),
                       secondary={k: v[index] for k, v in self.secondary.items()})

    def concat(self, other: "Dataset") -> "Dataset":
        """This split's environments followed by ``other``'s (the same columns)."""
        if other.action_ids != self.action_ids:
            raise ValueError("datasets with different actions cannot be joined")

        def join(a, b):
            return None if a is None or b is None else np.concatenate([a, b])

        return Dataset(split=self.split, action_ids=self.action_ids, n_library=self.n_library,
                       cost=join(self.cost, other.cost), success=join(self.success, other.success),
                       time_s=join(self.time_s, other.time_s), status=self.status + other.status,
                       X=join(self.X, other.X), F=join(self.F, other.F),
                       info=self.info + other.info,
                       secondary={k: join(v, other.secondary[k]) for k, v in self.secondary.items()
                                  if k in other.secondary})


def dataset_from_records(split: str, records: list[EnvironmentRecord], action_ids: tuple[str, ...],
                         n_library: int, secondary: Sequence[str] = ()) -> Dataset:
    """The records of one split as a :class:`Dataset` with columns in ``action_ids`` order
    (the first ``n_library`` are the library's); ``secondary`` names the one-element arrays
    of the records to collect per action (NaN where a record has none)."""
    orders: dict[tuple[str, ...], np.ndarray | slice] = {}

    def order(rec: EnvironmentRecord) -> np.ndarray | slice:
        """Positions of ``action_ids`` in the record's own order (records mostly share one)."""
        if rec.action_ids not in orders:
            where = {a: i for i, a in enumerate(rec.action_ids)}
            positions = np.array([where[a] for a in action_ids], dtype=np.intp)
            same = len(rec.action_ids) == len(action_ids) and np.array_equal(
                positions, np.arange(len(action_ids)))
            orders[rec.action_ids] = slice(None) if same else positions
        return orders[rec.action_ids]

    def cols(rec: EnvironmentRecord, values: np.ndarray) -> np.ndarray:
        return values[order(rec)]

    def stack(name: str):
        arrays = [getattr(r, name) for r in records]
        return None if any(a is None for a in arrays) else np.stack(arrays)

    F = stack("F")
    return Dataset(
        split=split, action_ids=action_ids, n_library=n_library,
        cost=np.stack([cols(r, r.cost) for r in records]),
        success=np.stack([cols(r, r.success) for r in records]),
        time_s=np.stack([cols(r, r.time_s) for r in records]),
        status=tuple(tuple(np.asarray(r.status, dtype=object)[order(r)]) for r in records),
        X=stack("X"), F=None if F is None else F[:, :n_library],
        info=tuple(dict(r.info) for r in records),
        secondary={name: measures(records, action_ids, name) for name in secondary},
    )


def measures(records: list[EnvironmentRecord], action_ids: Sequence[str], name: str) -> np.ndarray:
    """The scalar array ``name`` of every action of every record, ``(n_records, n_actions)``."""
    out = np.full((len(records), len(action_ids)), np.nan)
    for i, record in enumerate(records):
        for j, action in enumerate(action_ids):
            value = record.arrays.get(action, {}).get(name)
            if value is not None and np.size(value):
                out[i, j] = float(np.ravel(value)[0])
    return out


