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

``--compare`` (an arm bundle) then answers the same test environments three ways in one
process, alternating per environment so load drifts hit all three alike: the bundle's planner
(CHOMP's compiled kernel, the scenario's default), the same planner with CHOMP's numpy
reference kernel, and OMPL RRTConnect alone (on a Drake ``SceneGraphCollisionChecker``, each
motion proven free, budgeted by collision queries, its path through the same post-processing
and certificate). It prints each one's solved count and the whole distribution of its query
time, failures included (median, p90, max), and the planner's median as a fraction of the
others'.

    python -m toolbox.run scenarios/quickstart_manipulation.yaml --out /tmp/q
    python benchmarks/query.py /tmp/q --budget 3
    python benchmarks/query.py reports/mbm_panda --queries 40 --compare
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


def _spread(values) -> str:
    a = 1e3 * np.asarray(values)
    return (f"median {np.median(a):8.1f} ms, p90 {np.percentile(a, 90):8.1f} ms, "
            f"max {a.max():8.1f} ms")


def compare(planner, n: int, budget: int) -> None:
    """The planner, its numpy-kernel twin and RRTConnect alone on the first ``n`` test
    environments, alternating per environment (see the module docstring)."""
    from toolbox.manipulation.domain import ManipulationDomain

    domain = planner.domain
    config = domain.config
    numpy_config = config.model_copy(update={"optimizer": config.optimizer.model_copy(update={"kernel": "numpy"})})
    rrt_config = config.model_copy(update={"fallback": config.fallback.model_copy(update={"enabled": True})})
    numpy_domain = ManipulationDomain(numpy_config, domain.random_seed)
    rrt_domain = ManipulationDomain(rrt_config, domain.random_seed)
    twin = type(planner)(planner.folder, planner.manifest, planner.method, planner.estimator)
    twin._scenario, twin._domain = planner.scenario, numpy_domain
    times = {"planner": [], "numpy kernel": [], "RRTConnect": []}
    solved = dict.fromkeys(times, 0)
    same_path = 0
    for i in range(n):
        environment = planner.environment("test", i)
        answers = {}
        for name in times:
            t0 = time.perf_counter()
            if name == "RRTConnect":
                ok = rrt_domain.evaluate_for_query(environment, rrt_domain.fallback_action()).success
            else:
                result = (planner if name == "planner" else twin).plan(environment, budget, fallback=False)
                ok, answers[name] = result.success, result.path
            times[name].append(time.perf_counter() - t0)
            solved[name] += bool(ok)
        a, b = answers["planner"], answers["numpy kernel"]
        same_path += (a is None and b is None) or (a is not None and b is not None and a.shape == b.shape
                                                   and np.allclose(a, b, atol=1e-6))
    print(f"  alternating per environment, {n} test environments, one core "
          f"(RRTConnect: {rrt_config.fallback.max_queries} collision queries at most):")
    for name, values in times.items():
        print(f"    {name:13s} solved {solved[name]:3d}/{n}  {_spread(values)}")
    ours = np.median(times["planner"])
    for name in ("numpy kernel", "RRTConnect"):
        print(f"  planner median / {name} median: {ours / np.median(times[name]):.3f}")
    print(f"  planner and numpy kernel returned the same path (1e-6 rad) on {same_path}/{n}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--method", default=None)
    parser.add_argument("--budget", type=int, default=3)
    parser.add_argument("--queries", type=int, default=50)
    parser.add_argument("--compare", action="store_true",
                        help="also the numpy kernel and RRTConnect alone, alternating (an arm bundle)")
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
    if args.compare:
        if not staged:
            print("  --compare needs an arm bundle (a domain with CHOMP and RRTConnect)", file=sys.stderr)
            return 2
        compare(planner, n, args.budget)
    return 0


if __name__ == "__main__":
    sys.exit(main())
