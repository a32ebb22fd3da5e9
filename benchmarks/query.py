"""Query latency of a run's saved model against the figure the run itself measured.

Loads ``RUN_DIR/model`` (the bundle ``python -m toolbox.run`` writes), then for the first
``--queries`` test environments of the run's scenario answers one query each, on one core,
the way a user would: features of the environment, the method's list for ``--budget``
actions, and (``plan``) evaluating the listed actions in order until one succeeds. It prints

- the bundle's load time (manifest, checksums, skops) and the domain's build time;
- median and p90 of the prediction alone and of the whole query, per query; for a domain with
  a post-processing stage also of the query to a certified path without it (features,
  prediction and optimizing the listed actions in order until one is certified);
- the run's own figures for the same test environments (``results.json``:
  ``predict_ms_per_query`` and ``query_latency_ms``, whose evaluation part is the stored
  evaluation time of the listed actions), and the ratio loaded / in-run;
- whether every loaded list equals the list the run reported.

    python -m toolbox.run scenarios/quickstart_manipulation.yaml --out /tmp/q
    python benchmarks/query.py /tmp/q --budget 3
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def _ms(values) -> str:
    a = 1e3 * np.asarray(values)
    return f"median {np.median(a):8.2f} ms, p90 {np.percentile(a, 90):8.2f} ms"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--method", default=None)
    parser.add_argument("--budget", type=int, default=3)
    parser.add_argument("--queries", type=int, default=50)
    args = parser.parse_args()
    results_path = args.run_dir / "results.json"
    if not (args.run_dir / "model" / "manifest.json").is_file() or not results_path.is_file():
        print(f"{args.run_dir}: no results.json and model/ (run python -m toolbox.run first)", file=sys.stderr)
        return 2
    import toolbox

    t0 = time.perf_counter()
    planner = toolbox.load(args.run_dir / "model", args.method)
    load_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    _ = planner.domain
    domain_s = time.perf_counter() - t0
    results = json.loads(results_path.read_text())
    ids = results["action_ids"]
    run_lists = results["methods"][planner.name]["test_lists"]
    n = min(args.queries, results["sizes"]["test"])
    from toolbox.domain import QueryEvaluation

    def fresh():  # environments built anew: nothing a domain keeps per environment is warm
        return [planner.environment("test", i) for i in range(n)]

    staged = isinstance(planner.domain, QueryEvaluation)
    predict, total, bare, same = [], [], [], 0
    for i, environment in enumerate(fresh()):
        features = planner.domain.features(environment)
        t0 = time.perf_counter()
        listed = planner.select_from_features(features, args.budget)
        predict.append(time.perf_counter() - t0)
        same += listed == [ids[j] for j in run_lists[i][: args.budget]]
    for environment in fresh():
        total.append(planner.plan(environment, args.budget, fallback=False).timings["total_s"])
    for environment in fresh() if staged else ():
        bare.append(planner.plan(environment, args.budget, fallback=False,
                                 postprocess=False).timings["total_s"])
    in_run = results["methods"][planner.name]
    print(f"{planner.name} on {results['scenario']['name']}: {n} test queries, budget {args.budget}, one core")
    print(f"  load bundle          {1e3 * load_s:8.1f} ms; build domain {1e3 * domain_s:8.1f} ms")
    print(f"  prediction (loaded)  {_ms(predict)}")
    print(f"  prediction (in run)  median {in_run['predict_ms_per_query']['median']:8.2f} ms "
          f"(ratio {1e3 * np.median(predict) / in_run['predict_ms_per_query']['median']:.2f})")
    print(f"  whole query (loaded) {_ms(total)}")
    if staged:
        print(f"  without post-processing (certified optimizer output) {_ms(bare)}")
    q = in_run.get("query_latency_ms", {})
    if q.get("median") is not None and args.budget == results["sizes"]["slots"]:
        print(f"  whole query (in run) median {q['median']:8.2f} ms, p90 {q['p90']:8.2f} ms "
              f"(ratio {1e3 * np.median(total) / q['median']:.2f}; the run's figure adds stored "
              "evaluation times)")
    print(f"  lists equal to the run's: {same}/{n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
