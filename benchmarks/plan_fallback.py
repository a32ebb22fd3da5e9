"""How many test queries a saved model solves through ``plan()``, without and with the fallback.

Loads a bundle (``DIR/model``) and plans each of the first ``--queries`` test environments of
the scenario it was trained by, the way a user would: ``plan(environment, budget, mode=...,
fallback=False)``; for every query that none of the listed actions solved, it then runs what
``plan(..., fallback=True)`` runs next, the domain's complete planner (for the arm RRTConnect
with proven edges, budgeted by the scenario's ``fallback.max_queries``, offered to a query
whether or not the run evaluated it on every scene). Prints the counts, the
seconds spent, and each query the fallback answered.

    python benchmarks/plan_fallback.py reports/mbm_panda/model --budget 3
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path)
    parser.add_argument("--method", default=None)
    parser.add_argument("--budget", type=int, default=None, help="actions listed (default: the run's N)")
    parser.add_argument("--mode", choices=("first", "best"), default="first")
    parser.add_argument("--queries", type=int, default=None, help="default: every test environment")
    args = parser.parse_args()
    import toolbox
    from toolbox.domain import QueryEvaluation

    planner = toolbox.load(args.model, args.method)
    domain = planner.domain
    backup = domain.fallback_action() if isinstance(domain, QueryEvaluation) else None
    n = planner.scenario.test if args.queries is None else min(args.queries, planner.scenario.test)
    solved = rescued = 0
    listed_s = fallback_s = 0.0
    for i in range(n):
        environment = planner.environment("test", i)
        t0 = time.perf_counter()
        result = planner.plan(environment, args.budget, mode=args.mode, fallback=False)
        listed_s += time.perf_counter() - t0
        solved += result.success
        if result.success or backup is None:
            continue
        t0 = time.perf_counter()
        evaluation = domain.evaluate_for_query(environment, backup)
        fallback_s += time.perf_counter() - t0
        rescued += evaluation.success
        print(f"  test {i}: listed {', '.join(result.actions)} failed; {backup} "
              f"{'succeeded' if evaluation.success else 'failed'} ({evaluation.status[:90]})")
    print(f"{planner.name}, {n} test queries, budget {args.budget or planner.manifest['slots']}, "
          f"mode {args.mode}:")
    print(f"  solved without the fallback: {solved}/{n} ({listed_s:.1f} s)")
    if backup is None:
        print("  the domain has no fallback")
    else:
        print(f"  solved with the fallback ({backup}): {solved + rescued}/{n} "
              f"(+{rescued}, {fallback_s:.1f} s on the {n - solved} failures)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
