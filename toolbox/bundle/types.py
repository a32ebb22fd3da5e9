"""The exact types a saved model bundle may hold, as skops names them.

:data:`ALLOWED` pairs each skops loader (the node class that builds a value) with the qualified
name it builds - for a method node, the class and the method. The pairs are the toolbox's
estimators, the scikit-learn estimators they hold, numpy arrays and builtin containers: what
saving a fitted model of every method kind and estimator kind the toolbox writes produces
(``tests/test_bundle_security.py`` saves them all again and compares the pairs it finds with
this list, so a new estimator or a scikit-learn that writes other types shows up there).
:data:`KIND_CLASSES` is the estimator class at the root of each method kind's file.
"""

from __future__ import annotations

PROTOCOL = 2
"""The skops format protocol the allow-list was derived for (skops 0.16)."""
_T = "toolbox.conseqopt."
_HGB = "sklearn.ensemble._hist_gradient_boosting."
ALLOWED = frozenset({
    ("DictNode", "builtins.dict"),
    ("ListNode", "builtins.list"),
    ("TupleNode", "builtins.tuple"),
    ("JsonNode", "builtins.str"),
    ("TypeNode", "builtins.str"),
    ("NdArrayNode", "numpy.ndarray"),
    ("NdArrayNode", "numpy.float64"),
    ("NdArrayNode", "numpy.uint64"),
    ("RandomGeneratorNode", "numpy.random._generator.Generator"),
    ("ObjectNode", _T + "baselines.RandomOrder"),
    ("ObjectNode", _T + "baselines.SortFirstSlot"),
    ("ObjectNode", _T + "baselines.StaticGreedy"),
    ("ObjectNode", _T + "baselines.SuccessRateOrder"),
    ("ObjectNode", _T + "cost_sensitive.ConstantScores"),
    ("ObjectNode", _T + "cost_sensitive.CostSensitiveRegression"),
    ("ObjectNode", _T + "cost_sensitive.OnlineSlackRescalingSVM"),
    ("ObjectNode", _T + "learners.ConSeqOptClassifier"),
    ("ObjectNode", _T + "learners.ConSeqOptRegressor"),
    ("ObjectNode", _T + "linear.LinearPredictor"),
    ("ObjectNode", _T + "objectives.BestCost"),
    ("ObjectNode", _T + "objectives.ProbabilityOfSuccess"),
    ("ObjectNode", _T + "scp.SCP"),
    ("MethodNode", _T + "cost_sensitive.ConstantScores.decision_function"),
    ("MethodNode", _T + "cost_sensitive.ConstantScores.predict"),
    ("MethodNode", _T + "cost_sensitive.CostSensitiveRegression.decision_function"),
    ("ObjectNode", "sklearn.pipeline.Pipeline"),
    ("ObjectNode", "sklearn.preprocessing._data.StandardScaler"),
    ("ObjectNode", "sklearn.linear_model._ridge.Ridge"),
    ("ObjectNode", "sklearn.ensemble._forest.ExtraTreesRegressor"),
    ("ObjectNode", "sklearn.tree._classes.ExtraTreeRegressor"),
    ("TreeNode", "sklearn.tree._tree.Tree"),
    ("MethodNode", "sklearn.ensemble._forest.ExtraTreesRegressor.predict"),
    ("ObjectNode", _HGB + "gradient_boosting.HistGradientBoostingRegressor"),
    ("ObjectNode", _HGB + "binning._BinMapper"),
    ("ObjectNode", _HGB + "predictor.TreePredictor"),
    ("ObjectNode", "sklearn._loss.loss.HalfSquaredError"),
    ("ObjectNode", "sklearn._loss.link.IdentityLink"),
    ("ObjectNode", "sklearn._loss.link.Interval"),
    ("LossNode", "sklearn._loss._loss.CyHalfSquaredError"),
    ("MethodNode", _HGB + "gradient_boosting.HistGradientBoostingRegressor.predict"),
})
"""Every (skops loader, qualified name) pair a bundle may hold; nothing else is built."""
LEGACY = frozenset({
    ("ObjectNode", _T + "linear.LinearPredictor"),
    ("MethodNode", _T + "cost_sensitive.CostSensitiveRegression.decision_function"),
    ("MethodNode", _T + "cost_sensitive.ConstantScores.predict"),
    ("MethodNode", _T + "cost_sensitive.ConstantScores.decision_function"),
    ("MethodNode", "sklearn.ensemble._forest.ExtraTreesRegressor.predict"),
    ("MethodNode", _HGB + "gradient_boosting.HistGradientBoostingRegressor.predict"),
})
"""Pairs of :data:`ALLOWED` that only bundles written before the learners' fast predict
callables were left out of their saved state hold (the callables are now rebuilt from the
fitted estimators on load: :class:`toolbox.conseqopt.derived.DerivedOnLoad`); such bundles
load as before."""

KIND_CLASSES = {
    "conseqopt_classifier": (_T + "learners.ConSeqOptClassifier",),
    "conseqopt_regressor": (_T + "learners.ConSeqOptRegressor",),
    "scp": (_T + "scp.SCP",),
    "sort_first_slot": (_T + "baselines.SortFirstSlot",),
    "static_greedy": (_T + "baselines.StaticGreedy",),
    "success_rate": (_T + "baselines.SuccessRateOrder",),
    "random_order": (_T + "baselines.RandomOrder",),
}
"""The estimator class a bundle's method of each kind holds at the root of its file."""
KIND_CLASSES["cross_validated"] = tuple(c for k, v in KIND_CLASSES.items() if k != "random_order" for c in v)
