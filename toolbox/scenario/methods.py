"""The methods a scenario compares, and the estimators they are built on (pydantic models).

A scenario's ``methods:`` list holds one model of the :data:`Method` union per entry, chosen
by its ``kind``::

    methods:
      - {kind: conseqopt_regressor, estimator: {kind: extra_trees, n_estimators: 200}}
      - kind: conseqopt_classifier
        estimator: {kind: slack_svm, n_epochs: 5}
      - {kind: reference, action: straight_line, name: No Seed}

The estimator specs (:data:`RegressorSpec`, :data:`CostSensitiveSpec`) are the ``estimator:``
sections of those entries. Every model is a :class:`~toolbox.scenario.schema.StrictModel` and builds
its own estimator next to its definition: ``build(context) -> (estimator, features)``, an
unfitted estimator with the common ``fit``/``predict`` shape and what it reads (``"X"``,
``"F"``, ``"outcomes"`` or ``"none"``); :class:`CrossValidatedMethod` builds its candidates
instead (:func:`toolbox.methods.build_method`). A method also says what it is
(``role``: learned, baseline, oracle or reference) and whether it can drive a domain's
closed loop from features alone (``drives_closed_loop``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import Field, model_validator

from toolbox.scenario.schema import StrictModel


# --- estimators -----------------------------------------------------------------------------
class RidgeSpec(StrictModel):
    """Ridge regression on standardized features."""

    kind: Literal["ridge"] = "ridge"
    alpha: float = Field(1.0, gt=0, le=1e12)
    """L2 regularization strength of the ridge regression (on standardized features); at most 1e12."""

    def build(self):
        from sklearn.linear_model import Ridge
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        return make_pipeline(StandardScaler(), Ridge(alpha=self.alpha))


class ExtraTreesSpec(StrictModel):
    """Extremely randomized trees (nonlinear, robust default for small data)."""

    kind: Literal["extra_trees"] = "extra_trees"
    n_estimators: int = Field(100, ge=1, le=2000)
    """Number of trees."""
    min_samples_leaf: int = Field(5, ge=1, le=1_000_000)
    """Fewest training samples a leaf may hold; larger values smooth the predictions. At most 1e6."""
    max_features: float = Field(1.0, gt=0, le=1)
    """Fraction of the features considered at each split (1.0 = all)."""

    def build(self):
        from sklearn.ensemble import ExtraTreesRegressor

        return ExtraTreesRegressor(n_estimators=self.n_estimators, min_samples_leaf=self.min_samples_leaf,
                                   max_features=self.max_features, n_jobs=1)


class GradientBoostingSpec(StrictModel):
    """Histogram gradient boosting."""

    kind: Literal["gradient_boosting"] = "gradient_boosting"
    max_iter: int = Field(100, ge=1, le=5000)
    """Boosting iterations (one tree each)."""
    learning_rate: float = Field(0.1, gt=0, le=1)
    """Shrinkage of each tree's contribution."""
    max_leaf_nodes: int = Field(15, ge=2, le=4096)
    """Largest number of leaves of each tree; at most 4096 (times max_iter trees)."""

    def build(self):
        from sklearn.ensemble import HistGradientBoostingRegressor

        return HistGradientBoostingRegressor(max_iter=self.max_iter, learning_rate=self.learning_rate,
                                             max_leaf_nodes=self.max_leaf_nodes)


RegressorSpec = Annotated[Union[RidgeSpec, ExtraTreesSpec, GradientBoostingSpec],
                          Field(discriminator="kind")]


class AutoSpec(StrictModel):
    """The learner chooses its own base estimator inside ``fit``: ridge (or the linear
    cost-sensitive reduction) or 20 extra trees at most 8 deep, by 3-fold cross-validation over
    the training environments on the list objective at N (trees only when they beat the linear
    one by more than a standard error); see ``toolbox.conseqopt.auto``."""

    kind: Literal["auto"] = "auto"

    def build(self) -> str:
        return "auto"


AutoRegressorSpec = Annotated[Union[RidgeSpec, ExtraTreesSpec, GradientBoostingSpec, AutoSpec],
                              Field(discriminator="kind")]


class RegressionReductionSpec(StrictModel):
    """Cost-sensitive classification by one regressor per class (predict the loss)."""

    kind: Literal["regression"] = "regression"
    regressor: RegressorSpec = RidgeSpec()
    """Regressor that predicts each class's cost; the class of smallest predicted cost wins."""

    def build(self):
        from toolbox import conseqopt as co

        return co.CostSensitiveRegression(self.regressor.build())


class SlackSVMSpec(StrictModel):
    """Online linear SVM with slack rescaling (the paper's rover learner)."""

    kind: Literal["slack_svm"] = "slack_svm"
    alpha: float = Field(1e-3, gt=0, le=1e12)
    """L2 regularization strength; the SGD step is 1 / (alpha (t + t0)). At most 1e12."""
    n_epochs: int = Field(5, ge=1, le=1000)
    """Shuffled passes of stochastic subgradient descent over the training examples."""
    eta0: float = Field(0.5, gt=0, le=1e6)
    """First SGD step size (it fixes t0 = 1 / (alpha eta0)); at most 1e6."""

    def build(self):
        from toolbox import conseqopt as co

        return co.OnlineSlackRescalingSVM(alpha=self.alpha, n_epochs=self.n_epochs, eta0=self.eta0)


CostSensitiveSpec = Annotated[Union[RegressionReductionSpec, SlackSVMSpec],
                              Field(discriminator="kind")]
AutoCostSensitiveSpec = Annotated[Union[RegressionReductionSpec, SlackSVMSpec, AutoSpec],
                                  Field(discriminator="kind")]


# --- methods --------------------------------------------------------------------------------
@dataclass(frozen=True)
class BuildContext:
    """What a method needs to build its estimator: the list length, the objective (not yet
    prepared), its own random state, and the columns of the domain's reference actions."""

    n_slots: int
    objective: Any
    random_state: int
    references: dict[str, int] = field(default_factory=dict)


class _Method(StrictModel):
    role: ClassVar[str] = "baseline"
    drives_closed_loop: ClassVar[bool] = True

    name: str | None = Field(None, min_length=1, max_length=60,
                             description="display name; default: the kind")
    closed_loop_slots: list[Annotated[int, Field(ge=1, le=1000)]] | None = Field(
        None, min_length=1, max_length=32, description="budgets N at which this method drives a "
        "domain's closed loop (some of evaluation.closed_loop_slots); default: all of them")

    @property
    def display_name(self) -> str:
        return self.name or self.kind  # type: ignore[attr-defined]


class ConSeqOptClassifierMethod(_Method):
    """Algorithm 1: a cost-sensitive classifier per slot on context features X."""

    kind: Literal["conseqopt_classifier"]
    estimator: AutoCostSensitiveSpec = AutoSpec()
    """Cost-sensitive classifier fitted for each slot on the context features X; the default ``{kind: auto}`` chooses between the linear reduction and trees by cross-validation in fit (``{kind: regression}``: the paper's ridge reduction)."""
    role: ClassVar[str] = "learned"

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.ConSeqOptClassifier(self.estimator.build(), n_slots=context.n_slots,
                                      objective=context.objective,
                                      random_state=context.random_state), "X"


class _RegressionMethod(_Method):
    """A method that scores actions by per-action features (F) with a regressor."""

    estimator: RegressorSpec = RidgeSpec()
    """Regressor that scores each action from its per-action features F."""
    predict_with_new_actions: bool = Field(
        False, description="list from the whole library, including the scenario's `new_actions` "
        "it was not trained on (Algorithm 2's claim)")
    max_train_actions: int | None = Field(
        None, ge=1, le=100_000, description="train on this many actions per environment (at "
        "random, the best always included); for large libraries")


class ConSeqOptRegressorMethod(_RegressionMethod):
    """Algorithm 2: a regressor per slot on per-action features F."""

    kind: Literal["conseqopt_regressor"]
    estimator: AutoRegressorSpec = AutoSpec()
    """Regressor that scores each action from its per-action features F; the default ``{kind: auto}`` chooses between ridge and trees by cross-validation in fit (``{kind: ridge}``: the paper's linear regressor)."""
    difference: Literal["abs", "signed"] = "abs"
    """How later slots compare an action's features with earlier picks: element-wise absolute (abs) or signed difference."""
    aggregate: Literal["concat", "min"] = Field(
        "concat", description="later slots see the differences to every earlier pick (concat, "
        "the paper's) or the distance to the nearest (min, fixed size for long lists)")
    role: ClassVar[str] = "learned"

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.ConSeqOptRegressor(self.estimator.build(), n_slots=context.n_slots,
                                     objective=context.objective, difference=self.difference,
                                     aggregate=self.aggregate, max_train_actions=self.max_train_actions,
                                     random_state=context.random_state), "F"


class SCPMethod(_RegressionMethod):
    """SCP (Ross et al. 2013): one regressor shared by every slot."""

    kind: Literal["scp"]
    n_rounds: int = Field(3, ge=0, le=50)
    """Aggregation rounds after round 0: each rolls out the current policy and refits the shared regressor on the grown data."""
    role: ClassVar[str] = "learned"

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.SCP(self.estimator.build(), n_slots=context.n_slots, objective=context.objective,
                      n_rounds=self.n_rounds, max_train_actions=self.max_train_actions,
                      random_state=context.random_state), "F"


class SortFirstSlotMethod(_RegressionMethod):
    """The first slot's regressor scores, sorted (the paper's absolute-benefit baseline)."""

    kind: Literal["sort_first_slot"]

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.SortFirstSlot(self.estimator.build(), n_slots=context.n_slots,
                                objective=context.objective, random_state=context.random_state), "F"


class StaticGreedyMethod(_Method):
    """One list for every environment, greedy on the mean marginal gain (Streeter & Golovin)."""

    kind: Literal["static_greedy"]

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.StaticGreedy(n_slots=context.n_slots, objective=context.objective), "X"


class SuccessRateMethod(_Method):
    """Actions by decreasing training success rate / mean benefit."""

    kind: Literal["success_rate"]

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.SuccessRateOrder(n_slots=context.n_slots, objective=context.objective), "X"


class RandomOrderMethod(_Method):
    """A random list per environment."""

    kind: Literal["random_order"]
    drives_closed_loop: ClassVar[bool] = False  # a closed-loop domain runs its own

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co

        return co.RandomOrder(n_slots=context.n_slots, random_state=context.random_state), "X"


class OracleMethod(_Method):
    """Greedy on each test environment's true outcomes: the upper bound."""

    kind: Literal["oracle"]
    actions: Literal["all", "library"] = "all"
    """`all`: the best of everything the scene offers (the library and the domain's reference
    actions); `library`: the best of the library alone."""
    role: ClassVar[str] = "oracle"
    drives_closed_loop: ClassVar[bool] = False  # it reads the outcomes

    def build(self, context: BuildContext) -> tuple[Any, str]:
        from toolbox import conseqopt as co
        from toolbox.conseqopt.baselines import OutcomeOracle

        return OutcomeOracle(co.Oracle(n_slots=context.n_slots, objective=context.objective)), "outcomes"


class ReferenceMethod(_Method):
    """Always the domain's reference action (e.g. the straight-line "No Seed")."""

    kind: Literal["reference"]
    action: str = Field(min_length=1)
    """The domain's reference action listed in every slot (e.g. straight_line)."""
    role: ClassVar[str] = "reference"
    drives_closed_loop: ClassVar[bool] = False  # not a policy

    def build(self, context: BuildContext) -> tuple[Any, str]:
        """A constant list; ``KeyError`` naming the action when the domain lacks it."""
        from toolbox.conseqopt.baselines import ConstantList

        if self.action not in context.references:
            raise KeyError(self.action)
        return ConstantList(context.references[self.action], context.n_slots), "none"


Candidate = Annotated[
    Union[ConSeqOptClassifierMethod, ConSeqOptRegressorMethod, SCPMethod, SortFirstSlotMethod,
          StaticGreedyMethod, SuccessRateMethod],
    Field(discriminator="kind"),
]


class CrossValidatedMethod(_Method):
    """One of several candidate methods, chosen by K-fold cross-validation on the training
    environments (the mean objective over slots 1..N of held-out lists); the chosen one is
    refitted on all of them. With static greedy among the candidates it falls back to the
    fixed list where the context does not pay."""

    kind: Literal["cross_validated"]
    candidates: list[Candidate] = Field(min_length=2, max_length=16)
    """The methods compared (2 to 16, each fitted once per fold); names default to their kinds
    and must be distinct."""
    folds: int = Field(5, ge=2, le=20)
    """Folds over the training environments (consecutive blocks)."""
    role: ClassVar[str] = "learned"

    @model_validator(mode="after")
    def _distinct_candidates(self):
        names = [c.display_name for c in self.candidates]
        if len(set(names)) != len(names):
            raise ValueError(f"candidates: give each candidate a distinct 'name'; found {names}")
        return self


Method = Annotated[
    Union[ConSeqOptClassifierMethod, ConSeqOptRegressorMethod, SCPMethod, SortFirstSlotMethod,
          StaticGreedyMethod, SuccessRateMethod, RandomOrderMethod, OracleMethod,
          ReferenceMethod, CrossValidatedMethod],
    Field(discriminator="kind"),
]
