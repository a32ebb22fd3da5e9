"""Contextual sequence optimization (ConSeqOpt): numpy and scikit-learn only, no robotics.

Outcome matrices are the common currency: ``outcomes`` of shape
``(n_environments, n_actions)`` holds a cost per action (lower is better, failures carry a
large finite penalty) or a success flag.

>>> import numpy as np
>>> from toolbox.conseqopt import ConSeqOptClassifier, GroupedProblem
>>> problem = GroupedProblem()
>>> train, test = problem.sample(200, random_state=1), problem.sample(50, random_state=2)
>>> model = ConSeqOptClassifier(n_slots=3).fit(train.X, train.costs)
>>> model.predict(test.X).shape
(50, 3)
"""

from toolbox.conseqopt.baselines import (
    FixedOrder,
    Oracle,
    RandomOrder,
    SortFirstSlot,
    StaticGreedy,
    SuccessRateOrder,
)
from toolbox.conseqopt.cost_sensitive import CostSensitiveRegression, OnlineSlackRescalingSVM
from toolbox.conseqopt.learners import (
    ConSeqOptClassifier,
    ConSeqOptRegressor,
    context_action_features,
    default_regressor,
)
from toolbox.conseqopt.metrics import (
    SlotCurves,
    bootstrap_ci,
    paired_difference_ci,
    slot_curves,
    summarize,
)
from toolbox.conseqopt.objectives import BestCost, Objective, ProbabilityOfSuccess, default_objective
from toolbox.conseqopt.scoring import list_scorer
from toolbox.conseqopt.scp import SCP
from toolbox.conseqopt.synthetic import GroupedProblem, InteractionProblem, SyntheticSample

__all__ = [
    "BestCost",
    "ConSeqOptClassifier",
    "ConSeqOptRegressor",
    "CostSensitiveRegression",
    "FixedOrder",
    "GroupedProblem",
    "InteractionProblem",
    "Objective",
    "OnlineSlackRescalingSVM",
    "Oracle",
    "ProbabilityOfSuccess",
    "RandomOrder",
    "SCP",
    "SlotCurves",
    "SortFirstSlot",
    "StaticGreedy",
    "SuccessRateOrder",
    "SyntheticSample",
    "bootstrap_ci",
    "context_action_features",
    "default_objective",
    "default_regressor",
    "list_scorer",
    "paired_difference_ci",
    "slot_curves",
    "summarize",
]
