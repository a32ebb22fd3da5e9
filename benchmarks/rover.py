"""Benchmark of the navigation domain (issue 5): speed targets and the oracle's headroom.

    python benchmarks/rover.py                 # all figures, 150 headroom runs at N = 30
    python benchmarks/rover.py --runs 580 --slots 5 10 30

Prints
* cost-to-go on a 512 x 512 map (target <= 0.5 s): graph build + one Dijkstra,
* one rover step with N = 30 (target < 1 ms): cost 30 paths, pick the cheapest, advance,
* texton features of one patch (target < 1 ms), for both feature kinds,
* the oracle-vs-Green–Kelly headroom on the default cluttered terrain (target: the oracle
  >= 15% cheaper at N = 30), over all runs (failures charged) and over runs both finished,
  with paired bootstrap 95% CIs, success rates and the terrain's class fractions.
Single process, no workers.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from toolbox.closed_loop import charge_failures  # noqa: E402
from toolbox.navigation.config import NavigationConfig, PaperFeatures, ProceduralMap  # noqa: E402
from toolbox.navigation.cost_to_go import CostToGoGraph  # noqa: E402
from toolbox.navigation.domain import NavigationDomain  # noqa: E402
from toolbox.navigation.library import descent_headings  # noqa: E402
from toolbox.navigation.terrain import generate_map  # noqa: E402


def median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def bench_cost_to_go(config: NavigationConfig) -> None:
    source = config.map.model_copy(update={"size_cells": 512})
    terrain = generate_map(source, config.terrain_classes, np.random.SeedSequence(1))
    free = np.argwhere(~terrain.lethal)
    goal = tuple(free[len(free) // 2])
    graph_s = median_time(lambda: CostToGoGraph(terrain.cost_per_m, terrain.cell_size_m), 5)
    graph = CostToGoGraph(terrain.cost_per_m, terrain.cell_size_m)
    dijkstra_s = median_time(lambda: graph.cost_to_go(goal), 5)
    cost_to_go = graph.cost_to_go(goal)
    heading_s = median_time(lambda: descent_headings(cost_to_go), 5)
    print(f"cost-to-go 512x512: graph {graph_s * 1e3:.0f} ms + Dijkstra {dijkstra_s * 1e3:.0f} ms "
          f"= {(graph_s + dijkstra_s) * 1e3:.0f} ms (target <= 500 ms; the domain builds the "
          f"graph once per map, Dijkstra once per goal); + descent headings for the heading "
          f"term {heading_s * 1e3:.0f} ms per goal")


def bench_step_and_features(domain: NavigationDomain, n_slots: int) -> None:
    state = domain.environment("test", 3)
    coster = domain.maps.get(state.split, state.map_index).coster
    goal = domain.goal_field(state.split, state.map_index, state.goal_m)
    pose = np.asarray(state.pose)
    library = domain.library
    first = domain.green_kelly_order()[:n_slots]
    drive = max(1, int(round(domain.config.rover.execute_fraction * library.n_steps)))

    def step(candidates: np.ndarray) -> np.ndarray:
        costs = coster.cost(pose, goal, candidates)
        best = int(np.argmin(costs.cost))
        heading = pose[2] + library.headings_rad[candidates[best], drive]
        return np.array([*costs.points_m[best, drive], heading])

    everything = np.arange(library.n_paths)
    for _ in range(50):
        step(first)
    step_s = median_time(lambda: step(first), 2000)
    oracle_s = median_time(lambda: step(everything), 300)
    print(f"rover step N={n_slots}: {step_s * 1e3:.3f} ms (target < 1 ms); oracle step "
          f"(all {library.n_paths} paths): {oracle_s * 1e3:.3f} ms")

    labels_s = median_time(lambda: domain.texton_model().labels(
        domain.terrain(state.split, state.map_index).overhead_rgb), 3)
    goal_xy = np.asarray(state.goal_m)
    for kind, dom in (("rover_frame", domain),
                      ("paper", NavigationDomain(domain.config.model_copy(
                          update={"features": PaperFeatures()}), domain.random_seed))):
        dom._textons = domain.texton_model()
        dom.context_features(state.split, state.map_index, pose, goal_xy)  # label map, once
        feature_s = median_time(
            lambda: dom.context_features(state.split, state.map_index, pose, goal_xy), 2000)
        print(f"texton features of one patch ({kind}, {dom.n_features} values): "
              f"{feature_s * 1e3:.3f} ms (target < 1 ms)")
    print(f"texton label map of one {domain.terrain('test', 0).shape[0]}^2 map (filter bank + "
          f"k-means assignment, once per map): {labels_s * 1e3:.0f} ms")


def bootstrap_gain(reference: np.ndarray, method: np.ndarray, rng: np.random.Generator,
                   n_boot: int = 2000) -> tuple[float, float, float]:
    """1 - mean(method) / mean(reference) with a paired bootstrap 95% CI."""
    point = 1.0 - method.mean() / reference.mean()
    picks = rng.integers(0, len(reference), (n_boot, len(reference)))
    gains = 1.0 - method[picks].mean(axis=1) / reference[picks].mean(axis=1)
    low, high = np.percentile(gains, [2.5, 97.5])
    return float(point), float(low), float(high)


def bench_headroom(domain: NavigationDomain, n_runs: int, slots: list[int]) -> None:
    terrain = domain.terrain("test", 0)
    fractions = {name: float((terrain.class_map == i).mean())
                 for i, name in enumerate(terrain.class_names)}
    print("terrain of test map 0: " + ", ".join(f"{k} {v:.1%}" for k, v in fractions.items()))
    rng = np.random.default_rng(0)
    for n_slots in slots:
        start = time.perf_counter()
        result = domain.closed_loop("test", list(range(n_runs)), {}, n_slots, record_paths=False)
        charge_failures(result)  # as a study charges them: a failure is its run's worst outcome
        elapsed = time.perf_counter() - start

        def column(method: str, key: str) -> np.ndarray:
            return np.array([run["results"][method][key] for run in result["runs"]], dtype=float)

        gk, oracle, rand = (column(m, "traversal_cost") for m in ("green_kelly", "oracle",
                                                                  "random_order"))
        ok = {m: column(m, "success").astype(bool) for m in ("green_kelly", "oracle", "random_order")}
        both = ok["green_kelly"] & ok["oracle"]
        g_all = bootstrap_gain(gk, oracle, rng)
        g_both = bootstrap_gain(gk[both], oracle[both], rng)
        g_rand = bootstrap_gain(gk, rand, rng)
        start_ctg = np.array([run["start_cost_to_go"] for run in result["runs"]])
        print(f"N={n_slots}, {n_runs} runs ({elapsed:.1f} s for 3 methods):")
        print(f"  oracle cheaper than Green–Kelly, all runs: {g_all[0]:.1%} "
              f"[{g_all[1]:.1%}, {g_all[2]:.1%}]   runs both finished ({both.sum()}): "
              f"{g_both[0]:.1%} [{g_both[1]:.1%}, {g_both[2]:.1%}]   (target >= 15%)")
        print(f"  random order vs Green–Kelly, all runs: {g_rand[0]:.1%} [{g_rand[1]:.1%}, {g_rand[2]:.1%}]")
        print(f"  success: Green–Kelly {ok['green_kelly'].mean():.1%}, oracle {ok['oracle'].mean():.1%}, "
              f"random {ok['random_order'].mean():.1%}")
        print(f"  mean traversal cost: Green–Kelly {gk.mean():.1f}, oracle {oracle.mean():.1f}, "
              f"random {rand.mean():.1f}; mean cost-to-go from the start {start_ctg.mean():.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=150, help="headroom runs per N")
    parser.add_argument("--slots", type=int, nargs="+", default=[30], help="budgets N")
    parser.add_argument("--seed", type=int, default=0, help="random_seed of the domain")
    parser.add_argument("--skip-headroom", action="store_true")
    args = parser.parse_args()
    config = NavigationConfig()
    assert isinstance(config.map, ProceduralMap)
    print(f"default navigation config: {config.map.size_cells}^2 cells at "
          f"{config.map.cell_size_m} m, library {config.library.n_paths} paths of "
          f"{config.library.length_m} m, |kappa| <= {config.library.max_curvature_per_m}/m")
    bench_cost_to_go(config)
    domain = NavigationDomain(config, args.seed)
    start = time.perf_counter()
    domain.texton_model()
    print(f"k-means texton fit ({config.textons.n_textons} centres, {config.map.n_train_maps} "
          f"training maps, {config.textons.n_fit_pixels} pixels): {time.perf_counter() - start:.1f} s")
    bench_step_and_features(domain, 30)
    if not args.skip_headroom:
        bench_headroom(domain, args.runs, args.slots)


if __name__ == "__main__":
    main()
