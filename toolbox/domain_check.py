"""The domain contract, checked on a live domain (in the spirit of gymnasium's ``check_env``).

:func:`check_domain` builds a couple of environments from seeds and checks what the pipeline
relies on: stable, unique action ids; a JSON-able evaluation key; one finite
:class:`~toolbox.domain.Evaluation` per action; features of the documented shapes; the same
outcomes and features for the same seed (determinism); plain data that pickles (so that
workers can send it back); and the declared optional capabilities. It raises
``AssertionError`` naming the first broken rule.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Sequence

import numpy as np

from toolbox.domain import (SPLITS, BatchedEvaluation, ClosedLoopDomain, Domain, Evaluation,
                            Features, HasInfo)


def _seed(split: str, index: int, entropy: int = 12345) -> np.random.SeedSequence:
    return np.random.SeedSequence(entropy=entropy, spawn_key=(SPLITS.index(split), index))


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise AssertionError(message)


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return np.array_equal(np.asarray(a), np.asarray(b))


def check_domain(domain: Domain, indices: Sequence[int] = (0, 1), max_actions: int | None = None) -> None:
    """Check ``domain`` against the contract; ``max_actions`` limits the actions evaluated
    (the first ones of the library, plus every reference) for expensive domains."""
    name = type(domain).__name__
    _check(isinstance(domain, Domain), f"{name} lacks a method of toolbox.domain.Domain")
    library, references = list(domain.action_ids()), list(domain.reference_ids())
    _check(len(library) > 0, f"{name}.action_ids() is empty")
    ids = library + references
    _check(all(isinstance(a, str) and a for a in ids), f"{name}: action ids must be non-empty strings")
    _check(len(set(ids)) == len(ids), f"{name}: action and reference ids must be unique")
    _check(list(domain.action_ids()) == library, f"{name}.action_ids() changes between calls")
    key = domain.evaluation_key()
    try:
        json.dumps(key, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise AssertionError(f"{name}.evaluation_key() is not strict JSON: {exc}") from None
    chosen = library[: max_actions or len(library)] + references
    width = None
    for split in SPLITS:
        for index in indices:
            first = domain.environment(split, index, _seed(split, index))
            again = domain.environment(split, index, _seed(split, index))
            pickle.dumps(first)
            if isinstance(first, HasInfo):
                json.dumps(dict(first.info), allow_nan=False)
            evaluations = domain.evaluate(first, chosen)
            _check(len(evaluations) == len(chosen),
                   f"{name}.evaluate returned {len(evaluations)} evaluations for {len(chosen)} actions")
            for action, e in zip(chosen, evaluations):
                _check(isinstance(e, Evaluation), f"{name}.evaluate must return Evaluation objects")
                _check(np.isfinite(e.cost), f"{name}: cost of {action!r} on {split} {index} is not finite")
                _check(isinstance(e.success, (bool, np.bool_)), f"{name}: success of {action!r} is not a bool")
                _check(e.time_s >= 0 and np.isfinite(e.time_s), f"{name}: time_s of {action!r} is invalid")
                _check(isinstance(e.status, str), f"{name}: status of {action!r} is not a string")
            pickle.dumps(evaluations)
            repeat = domain.evaluate(again, chosen)
            for action, e, r in zip(chosen, evaluations, repeat):
                _check((e.cost, bool(e.success), e.status) == (r.cost, bool(r.success), r.status),
                       f"{name}: {action!r} on {split} {index} differs between two environments "
                       "built from the same seed")
            features = domain.features(first)
            _check(isinstance(features, Features), f"{name}.features must return Features")
            _check(features.X is not None or features.F is not None, f"{name}: features have neither X nor F")
            if features.X is not None:
                _check(np.ndim(features.X) == 1, f"{name}: X must be 1-D (n_features,)")
                _check(bool(np.all(np.isfinite(features.X))), f"{name}: X has non-finite values")
            if features.F is not None:
                _check(np.ndim(features.F) == 2 and np.shape(features.F)[0] >= len(library),
                       f"{name}: F must be (n_actions, n_action_features); found {np.shape(features.F)}")
                _check(bool(np.all(np.isfinite(features.F))), f"{name}: F has non-finite values")
            shape = (np.shape(features.X) if features.X is not None else None,
                     np.shape(features.F) if features.F is not None else None)
            _check(width is None or width == shape, f"{name}: feature shapes differ between environments")
            width = shape
            repeat_features = domain.features(again)
            _check(_same(features.X, repeat_features.X) and _same(features.F, repeat_features.F),
                   f"{name}: features of {split} {index} differ between two builds from the same seed")
            pickle.dumps(features)
    if isinstance(domain, BatchedEvaluation):
        _check(int(domain.evaluation_batch) >= 1, f"{name}.evaluation_batch must be >= 1")
    if isinstance(domain, ClosedLoopDomain):
        _check(isinstance(domain.closed_loop_baseline, str), f"{name}.closed_loop_baseline must be a name")
        info = dict(domain.closed_loop_info)
        _check(info.get("baseline") == domain.closed_loop_baseline,
               f"{name}.closed_loop_info['baseline'] must equal closed_loop_baseline")
