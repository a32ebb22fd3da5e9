"""Seed evaluation throughput and quality of the manipulation domain's local optimizers.

For each optimizer (numpy CHOMP and Drake KinematicTrajectoryOptimization + SNOPT with its
plain default configuration) this samples scenes from the default scene distribution (or a
scenario's manipulation section), optimizes the straight line and all library seeds in each,
certifies and post-processes every result, and prints:

- seeds per second on the given number of worker processes (wall clock, with and without
  scene sampling), median and p90 time per seed (optimization, certificate, post-processing),
  the mean time per seed split into those phases (where it goes), certified success rate;
- the oracle (best certified library seed per scene) by the execution-time proxy and by
  TOPPRA, raw and post-processed; how often a wall-clock safety net fired (should be 0);
- with ``--independent-check 0.005``: how many successes a freshly built checker with zero
  padding, sampling every 0.005 rad, finds in collision (must be 0);
- the dataset figures the paper-size study is tuned for: straight-line failure rate, the
  fraction of scenes some library seed solves, the most successful single seed's success
  rate, and how often the most frequent best seed is the best one; per scene family too.

    python benchmarks/seed_evaluation.py --scenes 24 --trajopt-scenes 6 --workers 2

``--kernel both`` runs CHOMP with its numpy and its compiled (numba) hot path in alternation
(``--rounds`` times each, on the same scenes and seeds) and prints both seeds/s, both CHOMP
times per seed and how many seed outcomes differ between the kernels, e.g.

    python benchmarks/seed_evaluation.py --scenario scenarios/mbm_panda.yaml \
        --scenes 4 --trajopt-scenes 0 --workers 2 --kernel both --rounds 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from toolbox.workload import worker_count  # noqa: E402

_DOMAIN = None


def _domain(config_json: str):
    global _DOMAIN
    if _DOMAIN is None or _DOMAIN[0] != config_json:
        from toolbox.manipulation.config import ManipulationConfig
        from toolbox.manipulation.domain import ManipulationDomain

        _DOMAIN = (config_json, ManipulationDomain(
            ManipulationConfig.model_validate_json(config_json), random_seed=0))
    return _DOMAIN[1]


def _scalar(evaluation, name: str) -> float:
    value = evaluation.arrays.get(name)
    return float(value[0]) if value is not None else float("nan")


def _independent(scene, evaluations, step_rad: float, robot) -> list[bool]:
    """For each successful evaluation: does a fresh checker at ``step_rad`` find a collision?"""
    from toolbox.manipulation.judge.collision import independent_check

    sdf = scene.to_sdf()
    return [independent_check(sdf, e.arrays["trajectory"], step_rad, robot) is not None
            for e in evaluations if e.success]


def _evaluate_scene(task: tuple[str, int, int, bool, float]) -> dict:
    config_json, entropy, index, with_fallback, independent_step = task
    domain = _domain(config_json)
    t0 = time.perf_counter()
    scene = domain.environment("test", index, np.random.SeedSequence(entropy, spawn_key=(1, index)))
    t_scene = time.perf_counter() - t0
    from toolbox.manipulation.seeds.library import STRAIGHT_LINE

    ids = [STRAIGHT_LINE] + domain.action_ids()
    phases_before = dict(domain.phase_seconds)
    evaluations = domain.evaluate(scene, ids)
    phases = {k: domain.phase_seconds[k] - phases_before[k] for k in phases_before}
    fallback = domain.evaluate_fallback(scene) if with_fallback else None
    t1 = time.perf_counter()
    domain.features(scene)
    t_features = time.perf_counter() - t1
    checked = evaluations + ([fallback] if fallback is not None else [])
    t2 = time.perf_counter()
    independent = _independent(scene, checked, independent_step, domain.config.robot) if independent_step else []
    return {
        "family": scene.family,
        "success": [e.success for e in evaluations],
        "cost": [e.cost for e in evaluations],
        "time_s": [e.time_s for e in evaluations],
        "proxy_raw_s": [_scalar(e, "proxy_raw_s") for e in evaluations],
        "toppra_s": [_scalar(e, "toppra_s") for e in evaluations],
        "toppra_raw_s": [_scalar(e, "toppra_raw_s") for e in evaluations],
        "scene_s": t_scene,
        "features_s": t_features,
        "fallback": None if fallback is None else (
            fallback.success, fallback.time_s, fallback.cost, _scalar(fallback, "proxy_raw_s"),
            _scalar(fallback, "toppra_s")),
        "independent": independent,
        "independent_s": time.perf_counter() - t2,
        "safety_nets": sum("safety net" in e.status for e in checked),
        "phases_s": phases,
    }


def _dataset_figures(success: np.ndarray, cost: np.ndarray) -> dict:
    """Column 0 is the straight line, the rest the library."""
    lib_s, lib_c = success[:, 1:], cost[:, 1:]
    solved = lib_s.any(axis=1)
    best = np.argmin(lib_c, axis=1)[solved]
    counts = np.bincount(best, minlength=lib_s.shape[1]) if best.size else np.zeros(1)
    return {
        "straight_line_failure": float(1.0 - success[:, 0].mean()),
        "some_seed_succeeds": float(solved.mean()),
        "best_single_seed_success": float(lib_s.mean(axis=0).max()),
        "most_frequent_best_share": float(counts.max() / max(counts.sum(), 1)),
        "library_success": float(lib_s.mean()),
        "top_seeds_by_success": [int(i) for i in np.argsort(-lib_s.mean(axis=0))[:3]],
        "top_seeds_by_best": [int(i) for i in np.argsort(-counts)[:3]],
    }


def _oracle(success: np.ndarray, values: np.ndarray) -> float:
    """Mean over scenes solved by some library seed of the best library value."""
    lib = np.where(success[:, 1:], values[:, 1:], np.inf)
    best = lib.min(axis=1)
    return float(np.mean(best[np.isfinite(best)])) if np.isfinite(best).any() else float("nan")


def run(optimizer: dict, n_scenes: int, workers: int, base: dict, entropy: int,
        with_fallback: bool = False, independent_step: float = 0.0) -> dict:
    config = {**base, "optimizer": optimizer}
    config_json = json.dumps(config)
    tasks = [(config_json, entropy, i, with_fallback, independent_step) for i in range(n_scenes)]
    t0 = time.perf_counter()
    if workers > 1:
        with mp.get_context("fork").Pool(min(workers, n_scenes)) as pool:
            rows = pool.map(_evaluate_scene, tasks, chunksize=1)
    else:
        rows = [_evaluate_scene(t) for t in tasks]
    wall = time.perf_counter() - t0
    success = np.array([r["success"] for r in rows])
    cost = np.array([r["cost"] for r in rows])
    times = np.concatenate([r["time_s"] for r in rows])
    scene_s = np.array([r["scene_s"] for r in rows])
    n_seeds = success.size
    by_family = defaultdict(list)
    for i, r in enumerate(rows):
        by_family[r["family"]].append(i)
    # query latency without the learner: features + the three most successful seeds of this
    # run, optimized in that order until one succeeds (the prediction itself is not timed)
    seed_time = np.array([r["time_s"] for r in rows])
    order = 1 + np.argsort(-success[:, 1:].mean(axis=0))[:3]
    latency = []
    for i, r in enumerate(rows):
        spent = r["features_s"]
        for j in order:
            spent += seed_time[i, j]
            if success[i, j]:
                break
        latency.append(spent)
    values = {k: np.array([r[k] for r in rows]) for k in ("proxy_raw_s", "toppra_s", "toppra_raw_s")}
    independent = [c for r in rows for c in r["independent"]]
    # where the seeds' time goes: each phase's seconds per seed, the rest (setting up a
    # certifier, the seeds' own bookkeeping) as "other"
    phase_ms = {k: 1e3 * sum(r["phases_s"][k] for r in rows) / n_seeds
                for k in rows[0]["phases_s"] if k != "plan"}
    phase_ms["other"] = 1e3 * times.sum() / n_seeds - sum(phase_ms.values())
    quality = {
        "oracle_proxy_s": _oracle(success, cost),
        "oracle_proxy_raw_s": _oracle(success, values["proxy_raw_s"]),
        "oracle_toppra_s": _oracle(success, values["toppra_s"]),
        "oracle_toppra_raw_s": _oracle(success, values["toppra_raw_s"]),
        "independently_checked": len(independent),
        "false_successes": int(sum(independent)),
        "safety_nets_fired": int(sum(r["safety_nets"] for r in rows)),
    }
    fallback = [r["fallback"] for r in rows if r["fallback"] is not None]
    fallback_figures = {}
    # time outside the seeds (fallback planning, independent checks) comes out of seeds/s
    fallback_s = float(sum(f[1] for f in fallback)) + float(sum(r["independent_s"] for r in rows))
    if fallback:
        ok = np.array([f[0] for f in fallback])
        plan_s = np.array([f[1] for f in fallback])
        execution = np.array([f[2] for f in fallback])
        fallback_figures = {
            "fallback_success": float(ok.mean()),
            "fallback_median_plan_s": float(np.median(plan_s)),
            "fallback_mean_plan_plus_execution_s": float(np.mean(plan_s[ok] + execution[ok]))
            if ok.any() else float("nan"),
            "fallback_mean_proxy_s": float(np.mean(execution[ok])) if ok.any() else float("nan"),
            "fallback_mean_proxy_raw_s": float(np.mean([f[3] for f in fallback if f[0]]))
            if ok.any() else float("nan"),
            "fallback_mean_toppra_s": float(np.mean([f[4] for f in fallback if f[0]]))
            if ok.any() else float("nan"),
        }
    return {
        **fallback_figures,
        **quality,
        "optimizer": optimizer["kind"],
        "settings": {k: v for k, v in optimizer.items() if k != "kind"},
        "scenes": n_scenes,
        "seeds": n_seeds,
        "wall_s": wall,
        # the fallback's planning time (when run) is taken out of the wall time, per worker
        "seeds_per_s": n_seeds / max(wall - fallback_s / workers, 1e-9),
        "seeds_per_s_without_scene_sampling": n_seeds / max(
            wall - (fallback_s + scene_s.sum()) / workers, 1e-9),
        "median_seed_ms": float(np.median(times) * 1e3),
        "mean_seed_ms": float(np.mean(times) * 1e3),
        "mean_seed_phase_ms": phase_ms,
        "p90_seed_ms": float(np.percentile(times, 90) * 1e3),
        "median_scene_sampling_ms": float(np.median(scene_s) * 1e3),
        "median_features_ms": float(np.median([r["features_s"] for r in rows]) * 1e3),
        "median_query_latency_n3_ms": float(np.median(latency) * 1e3),
        "query_failures_n3": float(np.mean(~success[:, order].any(axis=1))),
        "success_rate": float(success.mean()),
        "per_seed": {"success": success.tolist(), "cost": cost.tolist()},  # scene × action
        **_dataset_figures(success, cost),
        "families": {
            f: {"scenes": len(ix), **_dataset_figures(success[ix], cost[ix])}
            for f, ix in sorted(by_family.items())
        },
    }


def _print(result: dict) -> None:
    print(f"\n== {result['optimizer']} {result['settings']}: {result['scenes']} scenes x 31 actions "
          f"({result['seeds']} optimizations), wall {result['wall_s']:.1f} s")
    print(f"  seeds/s {result['seeds_per_s']:.1f} (without scene sampling "
          f"{result['seeds_per_s_without_scene_sampling']:.1f}); per seed median "
          f"{result['median_seed_ms']:.0f} ms, p90 {result['p90_seed_ms']:.0f} ms; scene sampling "
          f"median {result['median_scene_sampling_ms']:.0f} ms; features "
          f"{result['median_features_ms']:.1f} ms")
    phases = ", ".join(f"{k} {v:.1f} ms" for k, v in result["mean_seed_phase_ms"].items())
    print(f"  where a seed's time goes (mean {result['mean_seed_ms']:.0f} ms per seed, one "
          f"worker's clock): {phases}")
    print(f"  query latency, features + 3 most successful seeds in order until one succeeds "
          f"(no prediction): median {result['median_query_latency_n3_ms']:.0f} ms; that fixed "
          f"list fails in {result['query_failures_n3']:.2f} of the scenes")
    print(f"  certified success {result['success_rate']:.3f}; straight-line failure "
          f"{result['straight_line_failure']:.2f}; some seed succeeds "
          f"{result['some_seed_succeeds']:.2f}; best single seed succeeds "
          f"{result['best_single_seed_success']:.2f}; most frequent best seed "
          f"{result['most_frequent_best_share']:.2f}")
    print(f"  oracle (best certified library seed, scenes some seed solves): proxy "
          f"{result['oracle_proxy_s']:.2f} s post-processed vs {result['oracle_proxy_raw_s']:.2f} s "
          f"raw; TOPPRA {result['oracle_toppra_s']:.2f} s vs {result['oracle_toppra_raw_s']:.2f} s raw; "
          f"wall-clock safety nets fired: {result['safety_nets_fired']}")
    if result["independently_checked"]:
        print(f"  independent check (fresh plant, zero padding): {result['false_successes']} of "
              f"{result['independently_checked']} successes collide")
    if "fallback_success" in result:
        print(f"  fallback (OMPL RRTConnect, its time taken out of seeds/s): success "
              f"{result['fallback_success']:.2f}, median plan {result['fallback_median_plan_s']:.2f} s, "
              f"mean plan+execution when solved {result['fallback_mean_plan_plus_execution_s']:.2f} s; "
              f"proxy {result['fallback_mean_proxy_s']:.2f} s post-processed vs "
              f"{result['fallback_mean_proxy_raw_s']:.2f} s raw, TOPPRA {result['fallback_mean_toppra_s']:.2f} s")
    for family, f in result["families"].items():
        print(f"    {family:12s} n={f['scenes']:3d} SL fail {f['straight_line_failure']:.2f}  "
              f"some seed {f['some_seed_succeeds']:.2f}  best seed {f['best_single_seed_success']:.2f}"
              f"  best share {f['most_frequent_best_share']:.2f}  library {f['library_success']:.2f}"
              f"  top seeds {f['top_seeds_by_success']} best {f['top_seeds_by_best']}")


def _compare_kernels(results: list[dict], workers: int) -> None:
    """Both kernels' seeds/s and CHOMP time per seed side by side, and how many seed outcomes
    (certified success) of each numba run differ from the first numpy run's, same scenes."""
    by_kernel = {k: [r for r in results if r["settings"]["kernel"] == k] for k in ("numpy", "numba")}
    for kernel, runs in by_kernel.items():
        rates = ", ".join(f"{r['seeds_per_s']:.1f}" for r in runs)
        optimize = ", ".join(f"{r['mean_seed_phase_ms']['optimize']:.1f}" for r in runs)
        print(f"CHOMP kernel {kernel}: seeds/s {rates}; optimize ms per seed {optimize} "
              f"({workers} workers)")
    reference = by_kernel["numpy"][0]["per_seed"]
    success, cost = np.array(reference["success"]), np.array(reference["cost"])
    for r in by_kernel["numba"]:
        other, other_cost = np.array(r["per_seed"]["success"]), np.array(r["per_seed"]["cost"])
        both = success & other
        rel = np.abs(other_cost[both] - cost[both]) / np.maximum(np.abs(cost[both]), 1e-12)
        print(f"numba vs numpy: {int((other != success).sum())} of {success.size} seed outcomes "
              f"differ; cost where both succeed: {int((rel > 0).sum())} differ, largest "
              f"relative difference {rel.max() if rel.size else 0.0:.2g}")


def _warm_kernels() -> None:
    """Compile (or load from numba's cache) the kernels once, before the workers fork."""
    from toolbox.manipulation.optimize.kernels import warm_up

    warm_up()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=24, help="scenes for CHOMP")
    parser.add_argument("--trajopt-scenes", type=int, default=6,
                        help="scenes for KinematicTrajectoryOptimization (0 skips it)")
    parser.add_argument("--workers", type=worker_count, default=2)
    parser.add_argument("--seed", type=int, default=2012)
    parser.add_argument("--config", default="{}",
                        help="JSON overrides of the manipulation section (without optimizer)")
    parser.add_argument("--scenario", help="take the manipulation section (robot, scenes, seeds) "
                        "from this scenario file, e.g. scenarios/mbm_panda_quick.yaml")
    parser.add_argument("--chomp", default="{}", help="JSON overrides of the CHOMP settings")
    parser.add_argument("--trajopt", default="{}",
                        help="JSON overrides of the KinematicTrajectoryOptimization settings")
    parser.add_argument("--fallback", action="store_true",
                        help="also run the OMPL fallback on every CHOMP scene (slows the run)")
    parser.add_argument("--independent-check", type=float, default=0.0, metavar="STEP_RAD",
                        help="re-check every success on a fresh plant and checker (zero "
                             "padding) sampling each edge at STEP_RAD, e.g. 0.005; 0 skips it")
    parser.add_argument("--kernel", choices=("numpy", "numba", "both"), default=None,
                        help="CHOMP's hot path: numpy, numba (compiled) or both in "
                             "alternation; default: the scenario's (numpy)")
    parser.add_argument("--rounds", type=int, default=1,
                        help="with --kernel both: runs of each kernel, alternating")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    base = json.loads(args.config)
    if args.scenario:
        from toolbox.scenario import load_scenario

        section = load_scenario(args.scenario).domain.model_dump(mode="json")
        chomp = section.pop("optimizer")
        args.chomp = json.dumps({**{k: v for k, v in chomp.items() if k != "kind"},
                                 **json.loads(args.chomp)})
        base = {**section, **base}
        base.pop("kind", None)
    if not args.fallback:
        base.setdefault("fallback", {"enabled": False})
    results = []
    chomp = {**json.loads(args.chomp), "kind": "chomp"}
    kernels = {None: [chomp.get("kernel", "numpy")], "both": ["numpy", "numba"] * args.rounds}.get(
        args.kernel, [args.kernel])
    if "numba" in kernels:
        _warm_kernels()
    runs = [({**chomp, "kernel": k}, args.scenes) for k in kernels] if args.scenes > 0 else []
    if args.trajopt_scenes > 0:
        runs.append(({**json.loads(args.trajopt), "kind": "kinematic_trajopt"}, args.trajopt_scenes))
    for optimizer, n in runs:
        result = run(optimizer, n, args.workers, base, args.seed,
                     with_fallback=args.fallback and optimizer["kind"] == "chomp",
                     independent_step=args.independent_check)
        _print(result)
        results.append(result)
    if len(kernels) > 1 and args.scenes > 0:
        _compare_kernels([r for r in results if r["optimizer"] == "chomp"], args.workers)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
