"""The methods a scenario compares, fitted: one common shape for learners, baselines, the
oracle and reference actions.

Each method spec (:mod:`toolbox.scenario.methods`) builds its own estimator; here every built
estimator is wrapped as a :class:`FittedMethod` that reads the features it needs from a
:class:`~toolbox.dataset.Dataset` and predicts ``(n_env, n_slots)`` lists of column indices.
The oracle reads the test outcomes themselves (its "features"); a reference action is a
constant list. :class:`MethodPolicy` is the picklable view a domain's closed loop calls.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from toolbox import conseqopt as co
from toolbox.scenario import model as sc
from toolbox.dataset import Dataset
from toolbox.domain import SPLITS, Features
from toolbox.scenario.methods import BuildContext, CrossValidatedMethod
from toolbox.scenario.loading import scenario_error


def objective_of(scenario: sc.Scenario) -> co.Objective:
    """The scenario's objective, not yet prepared on training outcomes."""
    spec = scenario.objective
    if spec.kind == "best_cost":
        return co.BestCost(normalizer=spec.normalizer)
    return co.ProbabilityOfSuccess()


def uses_success(scenario: sc.Scenario) -> bool:
    """Whether methods learn from success flags (ProbabilityOfSuccess) rather than costs."""
    return scenario.objective.kind == "probability_of_success"


@dataclass
class FittedMethod:
    """A method of the scenario, with what it needs at prediction time.

    ``features`` says what ``estimator`` reads: ``"X"`` (context), ``"F"`` (per-action),
    ``"outcomes"`` (the oracle) or ``"none"`` (a reference action). ``role`` is one of
    ``learned``, ``baseline``, ``oracle``, ``reference``.
    """

    name: str
    kind: str
    role: str
    estimator: object
    features: str
    success_outcomes: bool = False  # learn from success flags (ProbabilityOfSuccess), else costs
    n_fit: int = 0  # library actions seen in training (the first n_fit)
    n_predict: int = 0  # library actions it may list at test time (more: new actions, no retraining)
    drives_closed_loop: bool = False  # acts from features alone in a domain's closed loop
    fit_s: float = 0.0
    dagger: list = dataclasses.field(default_factory=list)  # one entry per DAgger round
    closed_loop_slots: list[int] | None = None  # budgets it drives a closed loop at (None: all)
    all_columns: bool = False  # reads the outcomes of every column (library and references)
    selection: dict = dataclasses.field(default_factory=dict)  # a cross-validated choice, if any
    spec: object = None  # the scenario entry that built the estimator (the chosen candidate's)
    random_state: int | None = None  # the estimator's seed
    index: int | None = None  # its place in the scenario's methods (the seed's stream)
    fit_inputs: np.ndarray | None = None  # what the last fit read (a bundle stores it to refit)
    fit_outcomes: np.ndarray | None = None

    def outcomes(self, data: Dataset) -> np.ndarray:
        if self.all_columns:
            return data.success if self.success_outcomes else data.cost
        matrix = data.library_success() if self.success_outcomes else data.library_cost()
        return matrix[:, : self.n_fit]

    def available_columns(self, data: Dataset) -> int:
        """How many columns (from the first) this method may list; regret is measured over them."""
        return data.cost.shape[1] if self.all_columns else self.n_predict

    def fit(self, data: Dataset) -> "FittedMethod":
        t0 = time.perf_counter()
        self.fit_inputs, self.fit_outcomes = self.inputs(data), self.outcomes(data)
        self.estimator.fit(self.fit_inputs, self.fit_outcomes)
        self.fit_s = time.perf_counter() - t0
        return self

    def predict(self, data: Dataset, rows: slice | np.ndarray | None = None) -> np.ndarray:
        rows = slice(None) if rows is None else rows
        return self.estimator.predict(self.inputs(data, predicting=True)[rows])

    def inputs(self, data: Dataset, predicting: bool = False) -> np.ndarray:
        """What the estimator reads from ``data`` (rows are environments)."""
        if self.features == "X":
            return data.context()
        if self.features == "F":
            return data.per_action(self.n_predict if predicting else self.n_fit)
        if self.features == "outcomes":
            return self.outcomes(data)
        return np.zeros((data.n, 0))

    @property
    def closes_loop(self) -> bool:
        """Whether the method drives a domain's closed loop (the oracle and random order are
        the domain's own built-in policies there; a reference action is not a policy)."""
        return self.drives_closed_loop

    def policy(self) -> "MethodPolicy":
        """Closed-loop view for a domain: features of one state -> ordered action indices."""
        if not self.drives_closed_loop:
            raise ValueError(f"method {self.name!r} cannot run closed loop from features alone")
        return MethodPolicy(self.estimator, self.features, self.n_predict)


@dataclass(frozen=True)
class MethodPolicy:
    """A fitted method as a :data:`toolbox.domain.Policy` (picklable: it travels to workers)."""

    estimator: object
    features: str
    n_predict: int

    def __call__(self, features: Features, n_slots: int | None = None) -> np.ndarray:
        """The first ``n_slots`` (default all) actions of the method's list for one state."""
        if self.features == "X":
            x = features.X if features.X is not None else np.ravel(features.F)
            return self.estimator.predict(np.asarray(x, dtype=float)[None], n_slots=n_slots)[0]
        F = None if features.F is None else np.asarray(features.F)[: self.n_predict]
        if F is None:
            F = co.context_action_features(np.asarray(features.X)[None], self.n_predict)[0]
        return self.estimator.predict(np.asarray(F, dtype=float)[None], n_slots=n_slots)[0]


def method_random_state(random_seed: int, index: int) -> int:
    """The learner seed of method ``index``: its own stream of the scenario's seed."""
    return int(np.random.SeedSequence(entropy=random_seed,
                                      spawn_key=(len(SPLITS), index)).generate_state(1)[0])


def build_context(scenario: sc.Scenario, random_state: int, references: dict[str, int]) -> BuildContext:
    """What a method spec of ``scenario`` builds its estimator from."""
    return BuildContext(n_slots=scenario.slots, objective=objective_of(scenario),
                        random_state=random_state, references=references)


def build_method(spec, index: int, scenario: sc.Scenario, data: Dataset) -> FittedMethod:
    """An unfitted method from its scenario entry (``methods[index]``)."""
    if isinstance(spec, CrossValidatedMethod):  # a choice among candidates, not one estimator
        return _cross_validated(spec, index, scenario, data)
    references = {a: j for j, a in enumerate(data.action_ids) if j >= data.n_library}
    context = build_context(scenario, method_random_state(scenario.random_seed, index), references)
    try:
        estimator, features = spec.build(context)
    except KeyError as exc:  # a reference action the domain does not have
        raise scenario_error(
            scenario, ("methods", index, "action"),
            f"unknown reference action {exc.args[0]!r}; this domain has "
            f"{list(references) or 'none'}") from None
    n_fit = data.n_library - scenario.new_actions
    n_predict = data.n_library if getattr(spec, "predict_with_new_actions", False) else n_fit
    return FittedMethod(spec.display_name, spec.kind, spec.role, estimator, features,
                        success_outcomes=uses_success(scenario), n_fit=n_fit, n_predict=n_predict,
                        drives_closed_loop=spec.drives_closed_loop,
                        closed_loop_slots=spec.closed_loop_slots,
                        all_columns=spec.role in ("oracle", "reference") and getattr(spec, "actions", "all") == "all",
                        spec=spec, random_state=context.random_state, index=index)


def _cross_validated(spec, index: int, scenario: sc.Scenario, data: Dataset) -> "CrossValidated":
    makers = {c.display_name: (lambda c=c: build_method(c, index, scenario, data)) for c in spec.candidates}
    first = next(iter(makers.values()))()
    success = uses_success(scenario)
    objective = objective_of(scenario).prepare(data.success if success else data.cost)
    return CrossValidated(spec.display_name, spec.kind, spec.role, first.estimator, first.features,
                          success_outcomes=success, n_fit=first.n_fit, n_predict=first.n_predict,
                          drives_closed_loop=first.drives_closed_loop,
                          closed_loop_slots=spec.closed_loop_slots, make=makers, folds=spec.folds,
                          objective=objective)


@dataclass
class CrossValidated(FittedMethod):
    """A method that picks one of its candidates by K-fold cross-validation on the training
    environments (mean objective of the held-out lists over slots 1..N), then refits the
    chosen one on all of them and predicts, and drives a closed loop, as that one."""

    make: dict = dataclasses.field(default_factory=dict)  # candidate name -> unfitted FittedMethod
    folds: int = 5
    objective: object = None  # prepared on the whole training split

    def fit(self, data: Dataset) -> "CrossValidated":
        t0 = time.perf_counter()
        blocks, scores = cross_validated_scores(self.make, data, self.folds, self.success_outcomes,
                                                self.objective)
        means = {name: float(np.mean(s)) for name, s in scores.items()}
        chosen = max(means, key=lambda name: (means[name], -list(means).index(name)))
        best = self.make[chosen]().fit(data)
        self.estimator, self.features = best.estimator, best.features
        self.n_predict, self.drives_closed_loop = best.n_predict, best.drives_closed_loop
        self.spec, self.random_state, self.index = best.spec, best.random_state, best.index
        self.fit_inputs, self.fit_outcomes = best.fit_inputs, best.fit_outcomes
        self.selection = {"folds": len(blocks), "chosen": chosen, "chosen_kind": best.kind,
                          "candidates": {name: {"mean_value": means[name], "per_fold": scores[name]}
                                         for name in self.make}}
        self.fit_s = time.perf_counter() - t0
        return self


def cross_validated_scores(make: dict, data: Dataset, folds: int, success_outcomes: bool,
                           objective) -> tuple[list[np.ndarray], dict[str, list[float]]]:
    """The folds (consecutive blocks of ``data``'s environments) and, per method of ``make``
    (name -> a maker of the unfitted method), the mean objective over slots 1..N of its lists
    for each held-out fold when fitted on the other folds."""
    from toolbox.conseqopt import slot_curves

    blocks = [b for b in np.array_split(np.arange(data.n), min(folds, data.n)) if b.size]
    scores: dict[str, list[float]] = {name: [] for name in make}
    for block in blocks:
        train, held = data.rows(np.setdiff1d(np.arange(data.n), block)), data.rows(block)
        outcomes = held.success if success_outcomes else held.cost
        for name, maker in make.items():
            lists = maker().fit(train).predict(held)
            scores[name].append(float(slot_curves(lists, outcomes, objective, held.success).value.mean()))
    return blocks, scores


def fit_method(method: FittedMethod, data: Dataset) -> FittedMethod:
    """``method`` fitted on ``data`` (timed in ``fit_s``)."""
    return method.fit(data)
