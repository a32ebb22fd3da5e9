"""The model a run leaves behind (``DIR/model/``) and the planning API that answers new queries.

A bundle is a folder::

    model/manifest.json        what was learned, from what, with which versions; file checksums
    model/<method>.skops       each fitted method's estimator, in skops' format (a large one may
                               be left out: the bundle stays within 25 MB)
    model/refit.npz            what each method was fitted on, to refit it (toolbox.portable)
    model/data_<field>.<ext>   a data file the scenario names (a learned seed library), copied

``manifest.json`` holds the scenario (as run), the library's action ids, the reference ids,
the objective and its normalizer, the domain's evaluation key (what the robot, scenes and
optimizer were), the toolbox / scikit-learn / Drake versions, a SHA-256 per file, each method's refit entry and
training score, and the default method (the learned one with the best training score).
On other toolbox or scikit-learn versions, or without its ``.skops`` file, a method is
refitted from ``refit.npz`` and verified against the lists the run predicted.
Estimators are written with skops (``skops.io``), not pickle. A bundle may come from a
stranger, so :func:`load` treats it as data: it checks the manifest's every field
(:mod:`toolbox.bundle.manifest`), reads the method's file once without following links and
checks its checksum and zip structure on those bytes (:mod:`toolbox.bundle.read`), checks
every node of its schema against an exact allow-list of types before skops builds anything
(:mod:`toolbox.bundle.types`, :mod:`toolbox.bundle.schema`), builds it from the same bytes
and checks its trees (:mod:`toolbox.bundle.trees`). Every refusal is one
:class:`~toolbox.bundle.read.BundleError` (a ``ValueError``) naming the file and what is wrong.

:class:`Planner` is the query side: ``select(environment)`` lists actions for one
environment (the rover's N paths for a state, the arm's seeds for a scene) in
milliseconds; ``plan(environment, budget)`` also evaluates them (until the first success, or
all of them for the cheapest) and returns what it did, with timings, and for the arm the
certified path timed.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.version import __version__
from toolbox.bundle.arrays import MAX_BUNDLE_BYTES, REFIT_FILE
from toolbox.bundle.manifest import BUNDLE_SCHEMA, MANIFEST, STRICT_VERSIONS, check_files, read_manifest
from toolbox.bundle.read import MAX_SKOPS_BYTES, BundleError, inspect_skops, read_bytes
from toolbox.bundle.schema import check_schema
from toolbox.bundle.trees import check_trees
from toolbox.bundle.types import KIND_CLASSES
from toolbox.domain import BundledFiles, Domain, Evaluation, Features
from toolbox.files import atomic_write_bytes, atomic_write_text
from toolbox.plan_result import PLAN_MODES, PlanResult
from toolbox.store import as_stored

def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def versions() -> dict[str, str | None]:
    """The versions a bundle records and must match when loaded."""
    return {"toolbox": __version__, "scikit-learn": _version("scikit-learn"),
            "numpy": _version("numpy"), "drake": _version("drake")}


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "method"


MANIFEST_RESERVE = 1_000_000
"""Bytes of a bundle's budget kept for its manifest (the committed reports' are about 21 kB)."""


def save_bundle(folder: Path, scenario, domain: Domain, fitted: list, normalizer: float | None,
                train=None, test=None) -> dict:
    """Write the fitted learners and baselines of a run to ``folder``; return its summary.

    With the run's ``train`` and ``test`` splits every method also gets refit data (see
    :mod:`toolbox.portable`) and the learned methods training scores, the best of which is the
    bundle's default method. The bundle stays within
    :data:`~toolbox.bundle.arrays.MAX_BUNDLE_BYTES`: the data files first, then the refit data
    of the methods with the smallest arrays first, then the ``.skops`` files smallest first; a
    ``.skops`` file that does not fit is left out (its method refits on load), and a method with
    neither is left out of the bundle (the summary's ``left_out``)."""
    import skops.io as sio

    from toolbox.evaluation import environments_key
    from toolbox.portable import RefitStore, default_method, refit_arrays, refit_entry, training_scores

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    scenario_json = scenario.model_dump(mode="json")
    if isinstance(domain, BundledFiles):  # data files travel with the bundle, named relatively
        for path, source in domain.bundled_files().items():
            name = f"data_{_slug('_'.join(map(str, path)))}{''.join(Path(source).suffixes[-1:])}"
            atomic_write_bytes(folder / name, Path(source).read_bytes())
            files[name] = _sha256(folder / name)
            section = scenario_json["domain"]
            for key in path[:-1]:
                section = section[key]
            section[path[-1]] = name
    room = MAX_BUNDLE_BYTES - MANIFEST_RESERVE - sum((folder / f).stat().st_size for f in files)
    saved = [m for m in fitted if m.role in ("learned", "baseline")]  # the oracle needs the
    # outcomes; a reference action needs no model
    store, refits = RefitStore(), {}
    if test is not None:
        payloads = {m.name: refit_arrays(m, test) for m in saved
                    if m.spec is not None and m.fit_inputs is not None}
        for name in sorted(payloads, key=lambda n: store.size(payloads[n])):
            if store.size(payloads[name]) <= room - sum(a.nbytes for a in store.arrays.values()):
                refits[name] = refit_entry(next(m for m in saved if m.name == name), store.add(payloads[name]))
    if refits:
        atomic_write_bytes(folder / REFIT_FILE, store.to_bytes())
        files[REFIT_FILE] = _sha256(folder / REFIT_FILE)
        room -= (folder / REFIT_FILE).stat().st_size
    blobs = {m.name: sio.dumps(m.estimator) for m in saved}
    for name in sorted(blobs, key=lambda n: len(blobs[n])):
        if len(blobs[name]) <= room:
            file = f"{_slug(name)}.skops"
            atomic_write_bytes(folder / file, blobs[name])
            files[file] = _sha256(folder / file)
            room -= len(blobs[name])
    scores = training_scores(scenario, saved, train) if train is not None else {}
    methods = [{"name": m.name, "kind": m.kind, "role": m.role, "file": f"{_slug(m.name)}.skops",
                "features": m.features, "n_fit": m.n_fit, "n_predict": m.n_predict,
                "refit": refits.get(m.name), "training_score": scores.get(m.name)}
               for m in saved if m.name in refits or f"{_slug(m.name)}.skops" in files]
    manifest = {
        "schema": BUNDLE_SCHEMA, "versions": versions(),
        "scenario": scenario_json, "scenario_hash": scenario.digest(),
        "domain": scenario.domain.kind, "evaluation_key": environments_key(scenario, domain),
        "action_ids": list(domain.action_ids()), "reference_ids": list(domain.reference_ids()),
        "objective": {"kind": scenario.objective.kind, "normalizer": normalizer},
        "slots": scenario.slots, "methods": methods, "files": files,
        "default_method": default_method(methods) if methods else None,
    }
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))
    return {"path": folder.name, "methods": [m["name"] for m in methods],
            "default_method": manifest["default_method"],
            "refit_only": [m["name"] for m in methods if m["file"] not in files],
            "left_out": [m.name for m in saved if m.name not in {e["name"] for e in methods}],
            "bytes": sum((folder / f).stat().st_size for f in [*files, MANIFEST])}


class Planner:
    """A loaded bundle: one fitted method, its library and the domain it was trained for."""

    def __init__(self, folder: Path, manifest: dict, method: dict, estimator):
        self.folder, self.manifest, self.method, self.estimator = folder, manifest, method, estimator
        self.action_ids: list[str] = manifest["action_ids"]
        self._domain: Domain | None = None
        self._scenario = None

    @property
    def name(self) -> str:
        return self.method["name"]

    @property
    def scenario(self):
        """The scenario the bundle was trained by (validated again)."""
        if self._scenario is None:
            from toolbox.scenario.model import Scenario

            bundled = [name for name in self.manifest["files"] if name.startswith("data_")]
            _check_files(self.folder, self.manifest, bundled)
            # files the bundle carries are named relative to it
            self._scenario = Scenario.model_validate_json(json.dumps(self.manifest["scenario"]),
                                                          context={"base_dir": str(self.folder)})
        return self._scenario

    @property
    def domain(self) -> Domain:
        """The domain, built on first use (for the arm: Drake plants; for the rover: maps)."""
        if self._domain is None:
            from toolbox.evaluation import build_domain, environments_key

            domain = build_domain(self.scenario)
            key = environments_key(self.scenario, domain)
            if key != self.manifest["evaluation_key"] or list(domain.action_ids()) != self.action_ids:
                raise ValueError(f"{self.folder}: this toolbox builds a different domain or library "
                                 "from the bundle's scenario than the one the bundle was trained on")
            self._domain = domain
        return self._domain

    def environment(self, split: str, index: int):
        """Environment ``index`` of ``split`` of the training scenario, built from its seed."""
        from toolbox.evaluation import environment_seed

        return self.domain.environment(split, index, environment_seed(self.scenario.random_seed, split, index))

    def _budget(self, budget: int | None) -> int:
        limit = self.method["n_predict"]
        budget = self.manifest["slots"] if budget is None else budget
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or not 1 <= budget <= limit:
            raise ValueError(f"The 'budget' parameter must be an int in [1, {limit}]. Got {budget!r} instead.")
        return int(budget)

    def select_from_features(self, features: Features, budget: int | None = None) -> list[str]:
        """The first ``budget`` actions of the method's list for features of one environment."""
        from toolbox import conseqopt as co

        n = self._budget(budget)
        if self.method["features"] == "X":
            x = features.X if features.X is not None else np.ravel(features.F)
            inputs = as_stored(np.asarray(x, dtype=float))[None]
        else:
            F = features.F
            if F is None:
                F = co.context_action_features(as_stored(np.asarray(features.X, dtype=float))[None],
                                               self.method["n_predict"])[0]
            inputs = as_stored(np.asarray(F, dtype=float)[: self.method["n_predict"]])[None]
        try:
            picks = np.asarray(self.estimator.predict(inputs.astype(float), n_slots=n)[0])
        except (ArithmeticError, AttributeError, IndexError, KeyError, TypeError) as exc:
            raise BundleError(f"{self.folder / self.method['file']}: the model fails to list actions "
                              f"({type(exc).__name__}: {str(exc)[:120]})") from None
        if picks.shape != (n,) or picks.dtype.kind not in "iu" or np.any(picks < 0) \
                or np.any(picks >= self.method["n_predict"]):
            raise BundleError(f"{self.folder / self.method['file']}: the model listed {picks.tolist()[:8]}, "
                              f"not {n} of the bundle's first {self.method['n_predict']} actions")
        return [self.action_ids[int(j)] for j in picks]

    def select(self, environment: Any, budget: int | None = None) -> list[str]:
        """The first ``budget`` actions of the method's list for one environment."""
        return self.select_from_features(self.domain.features(environment), budget)

    def plan(self, environment: Any, budget: int | None = None, *, mode: str = "first",
             fallback: bool = True, postprocess: bool = True) -> PlanResult:
        """List ``budget`` actions and evaluate them: until the first success (``mode="first"``,
        anytime) or all of them, keeping the cheapest success (``mode="best"``, the objective
        the list was learned for). When none succeeds and ``fallback`` is set, the domain's
        complete planner answers if it has one (the arm's: RRTConnect with proven edges, budgeted
        by collision queries, whether or not the run evaluated it on every scene).

        A domain with :class:`~toolbox.domain.QueryEvaluation` judges each action as in a run
        but skips what only a report reads, keys its random streams by the environment's
        content, and returns the certified path with a time parameterization of it;
        ``postprocess=False`` then returns the certified optimizer output without the
        post-processing stage. For a domain without that capability every action is judged
        by its ``evaluate``, and ``postprocess=False`` is refused."""
        from toolbox.domain import QueryEvaluation

        queryable = isinstance(self.domain, QueryEvaluation)
        if mode not in PLAN_MODES:
            raise ValueError(f"The 'mode' parameter must be one of {list(PLAN_MODES)}. Got {mode!r} instead.")
        for name, value in (("fallback", fallback), ("postprocess", postprocess)):
            if not isinstance(value, bool):
                raise ValueError(f"The '{name}' parameter must be a bool. Got {value!r} instead.")
        if not postprocess and not queryable:
            raise ValueError("The 'postprocess' parameter can be False only for a domain that "
                             f"implements toolbox.domain.QueryEvaluation; {type(self.domain).__name__} "
                             "does not (it has no post-processing to leave out).")

        def evaluate(action: str) -> Evaluation:
            return (self.domain.evaluate_for_query(environment, action, postprocess) if queryable
                    else self.domain.evaluate(environment, [action])[0])

        t0 = time.perf_counter()
        features = self.domain.features(environment)
        t1 = time.perf_counter()
        actions = self.select_from_features(features, budget)
        t2 = time.perf_counter()
        tried, evaluations = [], []
        for action in actions:
            tried.append(action)
            evaluations.append(evaluate(action))
            if evaluations[-1].success and mode == "first":
                break
        wins = [i for i, e in enumerate(evaluations) if e.success]
        backup = self.domain.fallback_action() if queryable and fallback else None
        if not wins and backup is not None:
            tried.append(backup)
            evaluations.append(evaluate(backup))
            wins = [len(tried) - 1] if evaluations[-1].success else []
        pick = min(wins, key=lambda i: (evaluations[i].cost, i)) if wins else len(tried) - 1
        evaluation = evaluations[pick] if evaluations else None
        ok = bool(wins)
        path = timed = None
        if ok and queryable:
            path = evaluation.arrays["path"]
            timed = self.domain.time_path(environment, path)
        t3 = time.perf_counter()
        return PlanResult(actions, tried, ok, tried[pick] if ok else None, evaluation,
                          {"features_s": t1 - t0, "predict_s": t2 - t1, "evaluate_s": t3 - t2,
                           "total_s": t3 - t0}, mode, [float(e.cost) for e in evaluations],
                          [bool(e.success) for e in evaluations],
                          ok and backup is not None and pick == len(actions), path, timed)


def _manifest(folder: Path) -> dict:
    return read_manifest(Path(folder))


def _version_differences(manifest: dict) -> list[str]:
    """The versions a bundle must match that differ from this installation's."""
    here = versions()
    return [f"{k} {v} (this installation: {here.get(k)})" for k, v in manifest["versions"].items()
            if k in STRICT_VERSIONS and here.get(k) != v]


def _check_files(folder: Path, manifest: dict, names: list[str]) -> None:
    """The files ``names`` must be listed, there and unchanged."""
    check_files(Path(folder), manifest, names)


def _checked_file(folder: Path, method: dict, digest: str) -> tuple[bytes, list[str]]:
    """The bytes of ``method``'s file and the types it builds, once its checksum, zip and
    schema are checked."""
    path = folder / method["file"]
    try:
        data = read_bytes(folder, method["file"], MAX_SKOPS_BYTES, "model file")
    except FileNotFoundError:
        raise BundleError(f"{path}: listed in the manifest but missing") from None
    if hashlib.sha256(data).hexdigest() != digest:
        raise BundleError(f"{path}: checksum mismatch (the file was changed after the run wrote it)")
    schema, headers = inspect_skops(data, path)
    try:
        parsed = json.loads(schema)
    except (ValueError, RecursionError) as exc:
        raise BundleError(f"{path}: schema.json is not JSON ({str(exc)[:120]})") from None
    return data, check_schema(parsed, headers, KIND_CLASSES[method["kind"]], path)


def _estimator(folder: Path, method: dict, digest: str):
    """The estimator of ``method``'s file, built by skops from its checked bytes."""
    data, trusted = _checked_file(folder, method, digest)
    import skops.io as sio  # after the checks: its first import takes seconds
    path = folder / method["file"]
    try:
        estimator = sio.loads(data, trusted=trusted)
    except Exception as exc:  # the checked nodes still hold data the estimator classes refuse
        raise BundleError(f"{path}: cannot be built ({type(exc).__name__}: {str(exc)[:160]})") from None
    check_trees(estimator, path)
    return estimator


def load(folder, method: str | None = None) -> Planner:
    """The planner of one method of a bundle (default: the bundle's default method, the learned
    method with the best training score; for a bundle before portable bundles, its first
    learned method).

    With this installation's toolbox and scikit-learn versions and the method's ``.skops``
    file in the bundle, the estimator is that file's, built after every check. Otherwise (other
    versions, or a ``.skops`` file left out) it is refitted from the bundle's refit data and
    verified against the lists the run predicted (:func:`toolbox.portable.refit_estimator`).

    Raises :class:`~toolbox.bundle.read.BundleError` (a ``ValueError``) for a missing,
    corrupt or hostile bundle, a missing or changed file of the method, a refit that lists
    other actions than the run's, another version without refit data, or an unknown method
    name. Only the method's own files are read and checked: a bundle may be shipped without
    the others.
    """
    folder = Path(folder)
    manifest = _manifest(folder)
    entries = {m["name"]: m for m in manifest["methods"]}
    if not entries:
        raise BundleError(f"{folder}: the bundle holds no fitted method")
    if method is None:
        method = manifest.get("default_method") or next(
            (m["name"] for m in manifest["methods"] if m["role"] == "learned"), manifest["methods"][0]["name"])
    if not isinstance(method, str) or method not in entries:
        raise BundleError(f"The 'method' parameter must be one of {list(entries)}. Got {method!r} instead.")
    entry = entries[method]
    differ = _version_differences(manifest)
    refit = entry.get("refit")
    shipped = entry["file"] in manifest["files"] and (refit is None or os.path.lexists(folder / entry["file"]))
    if shipped and not differ:
        return Planner(folder, manifest, entry, _estimator(folder, entry, manifest["files"][entry["file"]]))
    if refit is None and manifest["schema"] >= 2:
        raise BundleError(f"{folder}: the bundle was written with {', '.join(differ)} and holds no refit "
                          f"data for {method!r} (its arrays did not fit the bundle's size bound); "
                          "retrain with python -m toolbox.run on this installation")
    if refit is None:
        raise BundleError(f"{folder}: the bundle was written with {', '.join(differ)} and predates "
                          "portable bundles (it holds no refit data); rewrite it on this installation "
                          "with python -m toolbox.run SCENARIO.yaml --out DIR (its scenario is the "
                          "manifest's 'scenario')")
    from toolbox.portable import refit_estimator

    planner = Planner(folder, manifest, entry, None)
    planner.estimator = refit_estimator(folder, manifest, entry, planner.scenario)
    return planner
