"""ConSeqOpt on the synthetic grouped problem at the paper's size.

310 train / 212 test environments, 30 actions in 6 families that fail together, 17 context
and 17 per-action features, N = 3. Prints, per method and slot, the failures, mean best
cost and objective value with 95% bootstrap CIs, then the fit time and the per-environment
predict latency (one environment per call, median of 212 calls).
Targets: fit < 1 s, predict < 2 ms per environment.

    python benchmarks/conseqopt_synthetic.py [--seed 0]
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
    GroupedProblem,
    OnlineSlackRescalingSVM,
    Oracle,
    RandomOrder,
    SortFirstSlot,
    StaticGreedy,
    SuccessRateOrder,
    bootstrap_ci,
    paired_difference_ci,
    slot_curves,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="problem and sampling seed")
    args = parser.parse_args()
    problem = GroupedProblem(problem_seed=args.seed)
    train = problem.sample(310, random_state=[args.seed, 1])
    test = problem.sample(212, random_state=[args.seed, 2])
    objective = BestCost().prepare(train.costs)
    n_slots = 3
    methods = {
        "ConSeqOpt regression (Alg. 2)": (ConSeqOptRegressor(n_slots=n_slots, random_state=0), "F"),
        "ConSeqOpt classif. ridge (Alg. 1)": (ConSeqOptClassifier(n_slots=n_slots, random_state=0), "X"),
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
        lists = method.predict(Xte)
        latencies = []
        for i in range(len(Xte)):
            t0 = time.perf_counter()
            method.predict(Xte[i : i + 1])
            latencies.append(time.perf_counter() - t0)
        rows.append((name, fit_s, 1e3 * float(np.median(latencies)), lists))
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


if __name__ == "__main__":
    main()
