"""Input checks shared by the estimators: errors name the parameter and the expected shape."""

from __future__ import annotations

import numpy as np


def check_outcomes(outcomes, name: str = "outcomes") -> np.ndarray:
    """A finite 2-D array ``(n_environments, n_actions)`` (bool kept as bool)."""
    arr = np.asarray(outcomes)
    if arr.ndim != 2:
        raise ValueError(
            f"'{name}' must have shape (n_environments, n_actions). Got an array of shape "
            f"{arr.shape} instead."
        )
    if arr.dtype != bool:
        try:
            arr = arr.astype(float, copy=False)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"'{name}' must be numeric. Got dtype {arr.dtype} instead.") from exc
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise ValueError(
                f"'{name}' must be finite (give failures a large finite penalty). "
                f"Got {arr[tuple(bad)]} at [{bad[0]}, {bad[1]}]."
            )
    return arr


def check_lists(lists, outcomes_shape: tuple[int, int], name: str = "lists") -> np.ndarray:
    """Integer action indices of shape ``(n_environments, k)`` within the library."""
    arr = np.asarray(lists)
    n_env, n_actions = outcomes_shape
    if arr.ndim != 2 or arr.shape[0] != n_env:
        raise ValueError(
            f"'{name}' must have shape (n_environments={n_env}, k). Got {arr.shape} instead."
        )
    if arr.size == 0:
        return arr.astype(np.intp).reshape(n_env, 0)
    if not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"'{name}' must hold integer action indices. Got dtype {arr.dtype}.")
    if arr.min() < 0 or arr.max() >= n_actions:
        raise ValueError(
            f"'{name}' holds action indices outside [0, {n_actions}). Got range "
            f"[{arr.min()}, {arr.max()}]."
        )
    return arr.astype(np.intp, copy=False)


def check_context(X, n_env: int | None = None, name: str = "X") -> np.ndarray:
    """Context features ``(n_environments, n_features)``, finite."""
    arr = np.asarray(X, dtype=float)
    if arr.ndim != 2:
        raise ValueError(
            f"'{name}' must have shape (n_environments, n_features). Got an array of shape "
            f"{arr.shape} instead."
        )
    _check_rows(arr, n_env, name)
    return arr


def check_action_features(F, n_env: int | None = None, n_actions: int | None = None,
                          name: str = "F") -> np.ndarray:
    """Per-action features ``(n_environments, n_actions, n_features)``, finite."""
    arr = np.asarray(F, dtype=float)
    if arr.ndim != 3:
        raise ValueError(
            f"'{name}' must have shape (n_environments, n_actions, n_features). Got an array "
            f"of shape {arr.shape} (rank {arr.ndim}) instead."
        )
    _check_rows(arr, n_env, name)
    if n_actions is not None and arr.shape[1] != n_actions:
        raise ValueError(
            f"'{name}' has {arr.shape[1]} actions but 'outcomes' has {n_actions}: shapes "
            f"(n_environments, n_actions, n_features) and (n_environments, n_actions) must agree."
        )
    return arr


def _check_rows(arr: np.ndarray, n_env: int | None, name: str) -> None:
    if n_env is not None and arr.shape[0] != n_env:
        raise ValueError(
            f"'{name}' has {arr.shape[0]} rows but 'outcomes' has {n_env}: one row per "
            f"environment is expected in both."
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"'{name}' must be finite. Got NaN or infinite values.")


def check_n_slots(n_slots, n_actions: int, owner: str) -> int:
    if isinstance(n_slots, bool) or not isinstance(n_slots, (int, np.integer)) or n_slots < 1:
        raise ValueError(
            f"The 'n_slots' parameter of {owner} must be an int >= 1. Got {n_slots!r} instead."
        )
    if n_slots > n_actions:
        raise ValueError(
            f"The 'n_slots' parameter of {owner} must be <= the number of actions "
            f"({n_actions}). Got {n_slots} instead."
        )
    return int(n_slots)


def check_predict_slots(n_slots, n_fitted: int, owner: str) -> int:
    """How many slots a ``predict`` fills: all fitted ones (None) or a prefix of them."""
    if n_slots is None:
        return n_fitted
    if (isinstance(n_slots, bool) or not isinstance(n_slots, (int, np.integer))
            or not 1 <= n_slots <= n_fitted):
        raise ValueError(
            f"The 'n_slots' argument of {owner}.predict must be None or an int in "
            f"[1, {n_fitted}] (a prefix of the fitted list). Got {n_slots!r} instead."
        )
    return int(n_slots)


def check_max_train_actions(value, owner: str):
    """None (every action) or a positive int: the actions per environment a slot trains on."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer))
                              or value < 1):
        raise ValueError(f"The 'max_train_actions' parameter of {owner} must be None or an "
                         f"int >= 1. Got {value!r} instead.")
    return value


def check_predict_context(estimator, X, owner: str | None = None) -> np.ndarray:
    """Context features at predict time: the fitted feature count."""
    X = check_context(X)
    if X.shape[1] != estimator.n_features_in_:
        raise ValueError(
            f"'X' has {X.shape[1]} features but {owner or type(estimator).__name__} was fitted "
            f"with {estimator.n_features_in_}: shape (n_environments, {estimator.n_features_in_}) "
            "expected."
        )
    return X


def check_predict_features(estimator, F, n_slots: int) -> np.ndarray:
    """Per-action features at predict time: any number of actions, the fitted feature count."""
    F = check_action_features(F)
    name = type(estimator).__name__
    if F.shape[2] != estimator.n_features_in_:
        raise ValueError(
            f"'F' has {F.shape[2]} features per action but {name} was fitted with "
            f"{estimator.n_features_in_}: shape (n_environments, n_actions, "
            f"{estimator.n_features_in_}) expected."
        )
    if F.shape[1] < n_slots:
        raise ValueError(f"'F' has {F.shape[1]} actions, fewer than the {n_slots} slots to fill.")
    return F
