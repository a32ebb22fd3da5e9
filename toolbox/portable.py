"""Portable bundles: what a bundle stores to refit each method, and the refit on load.

A fitted estimator in skops' format loads only with the scikit-learn (and toolbox) that wrote
it. So a bundle also stores, as plain arrays in ``refit.npz``, what each method was fitted on
(its training inputs, ``X`` or ``F``, and the outcome matrix; float32 where the values are
float32 numbers already, so nothing the fit reads changes), and, to verify a refit, the
inputs of the first :data:`VERIFY_ENVIRONMENTS` test environments with the lists the run's
fitted method predicted for them. The manifest's method entry names its arrays, the
scenario's method entry that built it (for a cross-validated method: the candidate it chose)
and its random state.

:func:`refit_estimator` builds the estimator again from that entry through the spec's own
``build`` (as :func:`toolbox.methods.build_method` does in a run), fits it on the stored
arrays and predicts the verification inputs: lists that differ from the stored ones are a
:class:`~toolbox.bundle.read.BundleError`, so a refit either reproduces the run's method or
is refused.

:func:`training_scores` gives each learned method a score computed on TRAINING data only
(5-fold cross-validation as a cross-validated method does; a cross-validated method's own
score for the candidate it chose); a bundle's default method is the best of them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from toolbox.bundle.arrays import REFIT_FILE, check_refit_arrays, read_arrays, write_arrays
from toolbox.bundle.read import BundleError

VERIFY_ENVIRONMENTS = 8
"""Test environments whose inputs and lists a bundle stores to verify a refit."""
SCORE_FOLDS = 5
"""Folds of the training environments a learned method is scored over for the default choice."""


def _compact(array: np.ndarray) -> np.ndarray:
    """``array`` as float32 when that holds exactly the same numbers, else as it is."""
    array = np.asarray(array)
    if array.dtype.kind == "f" and array.dtype != np.float32:
        narrow = array.astype(np.float32)
        if np.array_equal(narrow.astype(array.dtype), array, equal_nan=True):
            return narrow
    return array


def refit_arrays(method, test) -> dict[str, np.ndarray]:
    """The four arrays that refit and verify ``method`` (fitted in a run; ``test``: the run's
    test split)."""
    rows = slice(0, min(VERIFY_ENVIRONMENTS, test.n))
    verify_inputs = method.inputs(test, predicting=True)[rows]
    return {"inputs": _compact(method.fit_inputs), "outcomes": _compact(method.fit_outcomes),
            "verify_inputs": _compact(verify_inputs),
            "verify_lists": np.asarray(method.estimator.predict(verify_inputs), dtype=np.int64)}


class RefitStore:
    """The arrays of the bundle's ``refit.npz``, each stored once however many methods read it."""

    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}
        self._names: dict[str, str] = {}

    @staticmethod
    def _digest(array: np.ndarray) -> str:
        return hashlib.sha256(f"{array.dtype.str}{array.shape}".encode() + array.tobytes()).hexdigest()

    def add(self, arrays: dict[str, np.ndarray]) -> dict[str, str]:
        """Store ``arrays``; return the name of each in the file."""
        named = {}
        for key, array in arrays.items():
            digest = self._digest(array)
            if digest not in self._names:
                self._names[digest] = f"a{len(self.arrays)}"
                self.arrays[self._names[digest]] = array
            named[key] = self._names[digest]
        return named

    def size(self, arrays: dict[str, np.ndarray]) -> int:
        """Bytes ``arrays`` would add (uncompressed; arrays already stored add nothing)."""
        return sum(a.nbytes for a in arrays.values() if self._digest(a) not in self._names)

    def to_bytes(self) -> bytes:
        return write_arrays(self.arrays)


def refit_entry(method, names: dict[str, str]) -> dict:
    """The manifest's ``refit`` object of ``method`` whose arrays are stored as ``names``."""
    return {"file": REFIT_FILE, "spec": method.spec.model_dump(mode="json"),
            "random_state": int(method.random_state), **names}


def training_scores(scenario, fitted: list, train) -> dict[str, float]:
    """Per learned method, its mean objective over slots 1..N on held-out TRAINING folds."""
    from toolbox.methods import build_method, cross_validated_scores, objective_of, uses_success

    success = uses_success(scenario)
    objective = objective_of(scenario).prepare(train.success if success else train.cost)
    scores, makers = {}, {}
    for method in fitted:
        if method.role != "learned":
            continue
        if method.selection:  # a cross-validated method scored its chosen candidate so
            chosen = method.selection["chosen"]
            scores[method.name] = float(method.selection["candidates"][chosen]["mean_value"])
        else:
            makers[method.name] = _choice_fixed(
                method, lambda m=method: build_method(m.spec, m.index, scenario, train))
    if makers:
        _, folds = cross_validated_scores(makers, train, SCORE_FOLDS, success, objective)
        scores.update({name: float(np.mean(values)) for name, values in folds.items()})
    return {m.name: scores[m.name] for m in fitted if m.name in scores}


def _choice_fixed(method, maker):
    """``maker``, or for a learner that chose its own base estimator (``estimator="auto"``) a
    maker whose base is fixed to the candidate that fit chose on all training environments, so
    the scoring folds do not cross-validate once more inside every fold (the choice then saw
    the held-out fold: a small optimism, shared by no fixed-estimator method)."""
    from sklearn.base import clone

    chosen = getattr(method.estimator, "estimator_", None) if getattr(
        method.estimator, "cv_results_", None) is not None else None
    if chosen is None:
        return maker

    def fixed():
        built = maker()
        built.estimator.set_params(estimator=clone(chosen))
        return built

    return fixed


def default_method(methods: list[dict]) -> str:
    """The learned method with the best training score (the first of equals), else the first."""
    scored = [m for m in methods if m["role"] == "learned" and m.get("training_score") is not None]
    if not scored:
        return next((m["name"] for m in methods if m["role"] == "learned"), methods[0]["name"])
    return max(scored, key=lambda m: (m["training_score"], -methods.index(m)))["name"]


def refit_estimator(folder: Path, manifest: dict, entry: dict, scenario):
    """The estimator of ``entry`` fitted again on the bundle's stored arrays and verified.

    Raises
    ------
    BundleError
        The refit data is missing, hostile or of the wrong shape, the spec is not one the
        toolbox builds, or the refitted method lists other actions than the run's did.
    """
    from pydantic import TypeAdapter, ValidationError

    from toolbox.bundle.types import KIND_CLASSES
    from toolbox.methods import build_context
    from toolbox.scenario.methods import Method

    refit = entry["refit"]
    path = Path(folder) / refit["file"]
    arrays = read_arrays(Path(folder), refit["file"], manifest["files"][refit["file"]])
    inputs, outcomes, verify_inputs, verify_lists = check_refit_arrays(
        arrays, refit, entry, manifest["slots"], path)
    try:
        spec = TypeAdapter(Method).validate_python(refit["spec"])
    except ValidationError as exc:
        problem = exc.errors()[0]
        raise BundleError(f"{path}: {entry['name']}: spec: not a method the toolbox builds "
                          f"({'.'.join(map(str, problem['loc']))}: {problem['msg'][:100]})") from None
    allowed = [k for k in KIND_CLASSES if k != "cross_validated"] if entry["kind"] == "cross_validated" \
        else [entry["kind"]]
    if spec.kind not in allowed:
        raise BundleError(f"{path}: {entry['name']}: spec: kind {spec.kind!r}, expected one of {allowed}")
    n_library = len(manifest["action_ids"])
    references = {a: n_library + k for k, a in enumerate(manifest["reference_ids"])}
    estimator, features = spec.build(build_context(scenario, refit["random_state"], references))
    if features != entry["features"]:
        raise BundleError(f"{path}: {entry['name']}: spec: reads {features} features, the entry says "
                          f"{entry['features']}")
    try:
        estimator.fit(inputs.astype(float), outcomes)
        lists = np.asarray(estimator.predict(verify_inputs.astype(float)))
    except (ArithmeticError, IndexError, KeyError, TypeError, ValueError) as exc:
        raise BundleError(f"{path}: {entry['name']}: cannot be refitted from the stored arrays "
                          f"({type(exc).__name__}: {str(exc)[:120]})") from None
    if lists.shape != verify_lists.shape or not np.array_equal(lists, verify_lists):
        same_shape = lists.shape == verify_lists.shape
        differ = np.nonzero(~np.all(lists == verify_lists, axis=1))[0] if same_shape else [0]
        raise BundleError(f"{path}: {entry['name']}: refitted on this installation, it lists other actions "
                          f"than the run did for verification environment {int(differ[0])} (of "
                          f"{len(verify_lists)}); the bundle cannot be reproduced here")
    return estimator
