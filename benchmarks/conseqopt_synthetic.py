"""ConSeqOpt on the synthetic grouped problem at the paper's size, and what estimator="auto" costs.

310 train / 212 test environments, 30 actions in 6 families that fail together, 17 context
and 17 per-action features, N = 3. Prints, per method and slot, the failures, mean best
cost and objective value with 95% bootstrap CIs, then the fit time and the per-environment
predict latency (one environment per call, median of 212 calls).
Targets: fit < 1 s, predict < 2 ms per environment (the linear learners).

Then, for both ConSeqOpt learners with the linear estimator (ridge), the bounded extra trees
and ``estimator="auto"`` (the cross-validated choice between them, the default), on the grouped
problem at the paper's size and at the quickstart's (40 and 120 training environments), and on
the interaction problem (30 actions, 20 per-action features, where only the product of the
action's code and the context tells which action works) at the quickstart's sizes: success and
mean best cost at N = 3 on 212 test environments, fit seconds, predict ms per environment, and
what "auto" chose with its cross-validated scores (ridge / trees).

    OMP_NUM_THREADS=1 python benchmarks/conseqopt_synthetic.py [--seed 0] [--no-choice]

(one BLAS thread: on a shared machine a multi-threaded BLAS makes the small ridge fits several
times slower and noisier).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from toolbox.conseqopt import (
    SCP,
    BestCost,
    ConSeqOptClassifier,
    ConSeqOptRegressor,
    CostSensitiveRegression,
    GroupedProblem,
    InteractionProblem,
    OnlineSlackRescalingSVM,
    Oracle,
    RandomOrder,
    SortFirstSlot,
    StaticGreedy,
    SuccessRateOrder,
    bootstrap_ci,
    default_regressor,
    list_scorer,
    paired_difference_ci,
    slot_curves,
)
from toolbox.conseqopt.auto import bounded_extra_trees


def _latency_ms(method, features) -> float:
    """Median seconds of ``predict`` on one environment, in ms."""
    latencies = []
    for i in range(len(features)):
        t0 = time.perf_counter()
        method.predict(features[i : i + 1])
        latencies.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(latencies))


def estimator_choice(seed: int, n_slots: int) -> None:
    """Ridge, bounded extra trees and "auto" for both learners, on problems of several sizes."""
    grouped, interaction = GroupedProblem(problem_seed=seed), InteractionProblem(problem_seed=seed)
    problems = [(f"grouped {n}", grouped, n) for n in (310, 120, 40)]
    problems += [(f"interaction {n}", interaction, n) for n in (120, 40)]
    learners = {
        "regressor": (ConSeqOptRegressor, "F", default_regressor, bounded_extra_trees),
        "classifier": (ConSeqOptClassifier, "X", CostSensitiveRegression,
                       lambda: CostSensitiveRegression(bounded_extra_trees())),
    }
    success = list_scorer(k=n_slots, measure="success")
    best_cost = list_scorer(k=n_slots, measure="best_cost")
    print(f"estimator choice: success and mean best cost at N = {n_slots} on 212 test "
          "environments; fit s; predict ms per environment")
    header = (f"{'problem':16s} {'learner':10s} {'estimator':11s} {'fit s':>7s} {'pred ms':>8s} "
              f"{'success':>8s} {'cost':>6s}  auto chose (CV ridge / trees)")
    print(header)
    print("-" * len(header))
    for label, problem, n_train in problems:
        train = problem.sample(n_train, random_state=[seed, 1])
        test = problem.sample(212, random_state=[seed, 2])
        fixed = StaticGreedy(n_slots=n_slots).fit(train.X, train.costs)
        print(f"{label:16s} {'fixed list':10s} {'':11s} {'':>7s} {'':>8s} "
              f"{success(fixed, test.X, test.success):8.3f} {-best_cost(fixed, test.X, test.costs):6.2f}")
        for learner_name, (learner, kind, linear, trees) in learners.items():
            Xtr, Xte = getattr(train, kind), getattr(test, kind)
            for name, estimator in (("ridge", linear()), ("extra trees", trees()), ("auto", "auto")):
                model = learner(estimator, n_slots=n_slots, random_state=0)
                t0 = time.perf_counter()
                model.fit(Xtr, train.costs)
                fit_s = time.perf_counter() - t0
                chose = ""
                if model.cv_results_ is not None:
                    results = model.cv_results_
                    picked = results["candidate"][int(np.argmax(results["chosen"]))]
                    ridge_cv, trees_cv = results["mean_test_score"]
                    chose = f"{picked} ({ridge_cv:.3f} / {trees_cv:.3f})"
                print(f"{label:16s} {learner_name:10s} {name:11s} {fit_s:7.2f} "
                      f"{_latency_ms(model, Xte[:50]):8.2f} {success(model, Xte, test.success):8.3f} "
                      f"{-best_cost(model, Xte, test.costs):6.2f}  {chose}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="problem and sampling seed")
    parser.add_argument("--no-choice", action="store_true",
                        help="skip the comparison of ridge, extra trees and estimator='auto'")
    args = parser.parse_args()
    problem = GroupedProblem(problem_seed=args.seed)
    train = problem.sample(310, random_state=[args.seed, 1])
    test = problem.sample(212, random_state=[args.seed, 2])
    objective = BestCost().prepare(train.costs)
    n_slots = 3
    methods = {
        "ConSeqOpt regression (Alg. 2)": (
            ConSeqOptRegressor(default_regressor(), n_slots=n_slots, random_state=0), "F"),
        "ConSeqOpt classif. ridge (Alg. 1)": (
            ConSeqOptClassifier(None, n_slots=n_slots, random_state=0), "X"),
        "ConSeqOpt classif. SVM (Alg. 1)": (
            ConSeqOptClassifier(OnlineSlackRescalingSVM(), n_slots=n_slots, random_state=0), "X"),
        "SCP": (SCP(n_slots=n_slots, random_state=0), "F"),
        "SortFirstSlot (regression)": (SortFirstSlot(n_slots=n_slots), "F"),
        "StaticGreedy": (StaticGreedy(n_slots=n_slots), "X"),
        "SuccessRateOrder": (SuccessRateOrder(n_slots=n_slots), "X"),
        "RandomOrder": (RandomOrder(n_slots=n_slots, random_state=0), "X"),
    }
    print(f"synthetic grouped problem: train {train.costs.shape[0]}, test {test.costs.shape[0]}, "
          f"{train.costs.shape[1]} actions, X {train.X.shape[1]} / F {train.F.shape[2]} features, "
          f"N = {n_slots}, penalty {problem.penalty:g}")
    header = f"{'method':36s} {'fit s':>7s} {'pred ms':>8s}  " + "  ".join(
        f"{'k=' + str(k + 1) + ' fail':>9s} {'cost [95% CI]':>20s}" for k in range(n_slots))
    print(header)
    print("-" * len(header))
    values = {}
    rows = []
    for name, (method, kind) in methods.items():
        Xtr, Xte = getattr(train, kind), getattr(test, kind)
        t0 = time.perf_counter()
        method.fit(Xtr, train.costs)
        fit_s = time.perf_counter() - t0
        rows.append((name, fit_s, _latency_ms(method, Xte), method.predict(Xte)))
    oracle = Oracle(n_slots=n_slots).fit(train.X, train.costs)
    rows.append(("Oracle (greedy on true outcomes)", 0.0, float("nan"),
                 oracle.predict(test.X, test.costs)))
    for name, fit_s, pred_ms, lists in rows:
        curves = slot_curves(lists, test.costs, objective, test.success)
        values[name] = curves.value
        mean, low, high = bootstrap_ci(curves.best_cost)
        cells = "  ".join(
            f"{int(curves.failed[:, k].sum()):>9d} {mean[k]:6.2f} [{low[k]:5.2f},{high[k]:5.2f}]"
            for k in range(n_slots))
        print(f"{name:36s} {fit_s:7.3f} {pred_ms:8.3f}  {cells}")
    print()
    ours = "ConSeqOpt regression (Alg. 2)"
    for other in ("SortFirstSlot (regression)", "StaticGreedy", "ConSeqOpt classif. ridge (Alg. 1)"):
        d, lo, hi = paired_difference_ci(values[ours][:, -1], values[other][:, -1])
        print(f"objective at N={n_slots}: {ours} - {other} = {d:+.4f} [95% CI {lo:+.4f}, {hi:+.4f}]")
    if not args.no_choice:
        print()
        estimator_choice(args.seed, n_slots)


if __name__ == "__main__":
    main()
