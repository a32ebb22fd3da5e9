"""Time per call of each piece of CHOMP's hot path, numpy (the reference) against the compiled
numba kernels, on the waypoints of every seed of a few scenes (one process, one thread, CPU
time).

For each scene this takes the straight line and the library seeds' interior waypoints (one
CHOMP call's batch each) and times, per batch: the link poses, the sphere centres, the
obstacle term (broad phase, distances, hinge and forces; capped at the early-stop clearance as
CHOMP asks for it), the self-collision term, the chain rule to joint space and the whole
obstacle gradient. It prints the mean milliseconds per batch and the speed-up of each, and
how far apart the two whole gradients are (relative to each batch's largest component).

    python benchmarks/chomp_kernels.py --scenario scenarios/quickstart_manipulation.yaml --scenes 4
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolbox.manipulation.optimize import chain_kernels, chomp, kernels
from toolbox.manipulation.optimize.self_collision import (
    self_collision_pairs,
    self_forces,
)
from toolbox.manipulation.scene.broad_phase import near_obstacles
from toolbox.manipulation.scene.obstacles import signed_distance_gradient


def _numpy_obstacle_term(kin, poses, centers, boxes, eps, cap):
    """The numpy obstacle term as :func:`chomp.obstacle_gradient` computes it."""
    n_b, n_s = centers.shape[:2]
    b, s, k, d, clearances = near_obstacles(kin, poses, centers, boxes, max(eps, cap), False)
    active = d < eps
    b, s, k = b[active], s[active], k[active]
    cost, dc = chomp._hinge(d[active], eps)
    g = signed_distance_gradient(centers[b, s], boxes, k) * dc[:, None]
    flat = b * n_s + s
    v = np.stack([np.bincount(flat, g[:, i], minlength=n_b * n_s) for i in range(3)], axis=1)
    return v.reshape(n_b, n_s, 3), np.bincount(b, cost, minlength=n_b), clearances


def _timed(fn, repeats: int) -> float:
    """The process's CPU seconds per call (less noisy than the wall clock on a busy machine)."""
    t0 = time.process_time()
    for _ in range(repeats):
        fn()
    return (time.process_time() - t0) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="scenarios/quickstart_manipulation.yaml")
    parser.add_argument("--scenes", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=5, help="timed calls per batch")
    parser.add_argument("--self-weight", type=float, default=1.0,
                        help="the self-collision term's weight in the whole gradient")
    args = parser.parse_args()
    from toolbox.manipulation.domain import ManipulationDomain
    from toolbox.scenario import load_scenario

    config = load_scenario(args.scenario).domain
    domain = ManipulationDomain(config, random_seed=0)
    kin, opt = domain._kin, config.optimizer
    pairs = self_collision_pairs(config.robot)
    term = chomp.SelfTerm(pairs, args.self_weight, opt.self_collision_epsilon_m)
    eps, cap = opt.epsilon_m, opt.early_stop_clearance_m
    kernels.warm_up()
    pieces = {
        "link poses": (lambda q, *_: kin.link_poses(q),
                       lambda q, *_: chain_kernels.link_poses(kin, q)),
        "sphere centres": (lambda q, p, c, b: kin.sphere_centers(None, p),
                           lambda q, p, c, b: chain_kernels.sphere_centers(kin, p)),
        "obstacle term": (lambda q, p, c, b: _numpy_obstacle_term(kin, p, c, b, eps, cap),
                          lambda q, p, c, b: kernels.obstacle_forces(kin, p, c, b, eps, cap)),
        "self-collision term": (
            lambda q, p, c, b: self_forces(kin, pairs, p, c, chomp._hinge, term.epsilon_m, cap),
            lambda q, p, c, b: kernels.pair_forces(kin, p, c, pairs, term.epsilon_m, cap)),
        "chain rule": (lambda q, p, c, b: chomp._joint_gradient(kin, p, c, c * 0.01),
                       lambda q, p, c, b: chain_kernels.joint_gradient(kin, p, c, c * 0.01)),
        "whole gradient": (
            lambda q, p, c, b: chomp.obstacle_gradient(kin, q, b, eps, term, cap),
            lambda q, p, c, b: chomp.compiled_obstacle_gradient(kin, q, b, eps, term, cap)),
    }
    seconds = {name: [0.0, 0.0] for name in pieces}
    batches, worst = 0, 0.0
    for i in range(args.scenes):
        scene = domain.environment("test", i, np.random.SeedSequence(7, spawn_key=(1, i)))
        seeds = domain.seeds(scene)
        boxes = scene.obstacle_set()
        for seed in (seeds.straight, *seeds.library):
            q = np.ascontiguousarray(seed.waypoints[1:-1])
            poses = kin.link_poses(q)
            centers = kin.sphere_centers(None, poses)
            for name, (numpy_fn, numba_fn) in pieces.items():
                for k, fn in enumerate((numpy_fn, numba_fn)):
                    batch = (q, poses, centers, boxes)
                    seconds[name][k] += _timed(lambda fn=fn, batch=batch: fn(*batch),
                                               args.repeats)
            reference = chomp.obstacle_gradient(kin, q, boxes, eps, term, cap)[0]
            compiled = chomp.compiled_obstacle_gradient(kin, q, boxes, eps, term, cap)[0]
            scale = max(float(np.abs(reference).max()), 1e-300)
            worst = max(worst, float(np.abs(compiled - reference).max()) / scale)
            batches += 1
    print(f"{args.scenes} scenes, {batches} batches of {len(q)} waypoints, "
          f"{args.repeats} calls each; ms per batch, numpy vs numba:")
    for name, (t_numpy, t_numba) in seconds.items():
        print(f"  {name:20s} {1e3 * t_numpy / batches:7.3f}  {1e3 * t_numba / batches:7.3f}"
              f"  x{t_numpy / max(t_numba, 1e-12):.1f}")
    print(f"whole gradient, numba against numpy: largest difference {worst:.2g} of the "
          f"batch's largest component")


if __name__ == "__main__":
    main()
