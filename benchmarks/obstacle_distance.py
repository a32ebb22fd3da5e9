"""Signed distance from CHOMP-sized point clouds to obstacles: obstacles.py against boxes.py.

Points: 30 waypoints × 42 arm spheres, the size of CHOMP's hot-path call. Scenes: 15 yaw-only
boxes (today's scenes), timed with boxes.py and obstacles.py in the same run (target: the new
module at most ~10% slower), and a MotionBenchMaker-like set (10 boxes with arbitrary
quaternions + 4 cylinders). Prints the median time per call over ``--repeats`` batches, for
the distance alone, with the dense gradient, and for the sparse gradient of 500 pairs, and
checks the yaw-only answers are bit-identical.

    python benchmarks/obstacle_distance.py [--repeats 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

from tests.manipulation import yaw_boxes_reference as legacy
from toolbox.manipulation.scene.obstacles import (
    Box,
    Cylinder,
    ObstacleSet,
    signed_distance,
    signed_distance_gradient,
)


def _random_quaternion(rng: np.random.Generator) -> tuple[float, float, float, float]:
    q = rng.normal(size=4)
    return tuple(float(v) for v in q / np.linalg.norm(q))


def _medians_us(calls, repeats: int, batch: int = 10) -> list[float]:
    """Median time per call of each call, over ``repeats`` batches; the calls interleaved, in
    an order that turns every batch, so that load, clock drift and cache fall on all alike."""
    times = np.empty((repeats, len(calls)))
    for r in range(repeats):
        for shift in range(len(calls)):
            c = (r + shift) % len(calls)
            times[r, c] = timeit.timeit(calls[c], number=batch) / batch
    return list(1e6 * np.median(times, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200, help="timed batches of 10 calls per figure")
    parser.add_argument("--seed", type=int, default=0, help="scene and point seed")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    points = rng.uniform([0.0, -0.8, -0.1], [1.0, 0.8, 1.0], size=(30, 42, 3))
    centers = rng.uniform([0.2, -0.6, 0.0], [0.9, 0.6, 0.8], size=(15, 3))
    sizes = rng.uniform(0.05, 0.4, size=(15, 3))
    yaws = rng.uniform(-np.pi, np.pi, size=15)
    old_boxes = legacy.BoxSet.from_boxes(
        [legacy.Box(f"b{k}", tuple(c), tuple(s), float(y))
         for k, (c, s, y) in enumerate(zip(centers, sizes, yaws))])
    new_boxes = ObstacleSet.from_obstacles(
        [Box(f"b{k}", tuple(c), tuple(s), float(y))
         for k, (c, s, y) in enumerate(zip(centers, sizes, yaws))])
    mbm = ObstacleSet.from_obstacles(
        [Box(f"b{k}", tuple(centers[k]), tuple(sizes[k]), quaternion_wxyz=_random_quaternion(rng))
         for k in range(10)]
        + [Cylinder(f"c{k}", tuple(centers[10 + k]), float(sizes[10 + k, 0]),
                    float(2 * sizes[10 + k, 2]), _random_quaternion(rng)) for k in range(4)])
    pair_points = points.reshape(-1, 3)[rng.integers(0, 30 * 42, size=500)]
    pair_index = rng.integers(0, 15, size=500)
    mbm_index = rng.integers(0, 14, size=500)

    same = (np.array_equal(legacy.signed_distance(points, old_boxes, True)[0],
                           signed_distance(points, new_boxes, True)[0])
            and np.array_equal(legacy.signed_distance(points, old_boxes, True)[1],
                               signed_distance(points, new_boxes, True)[1])
            and np.array_equal(legacy.signed_distance_gradient(pair_points, old_boxes, pair_index),
                               signed_distance_gradient(pair_points, new_boxes, pair_index)))
    print(f"points {points.shape[:-1]}, median over {args.repeats} batches of 10 calls, "
          f"seed {args.seed}")
    print(f"yaw-only answers bit-identical to boxes.py: {same}")
    rows = [
        ("distance", lambda s: (lambda: legacy.signed_distance(points, s)),
         lambda s: (lambda: signed_distance(points, s))),
        ("distance+gradient", lambda s: (lambda: legacy.signed_distance(points, s, True)),
         lambda s: (lambda: signed_distance(points, s, True))),
        ("sparse gradient (500)",
         lambda s: (lambda: legacy.signed_distance_gradient(pair_points, s, pair_index)),
         lambda s: (lambda: signed_distance_gradient(pair_points, s, pair_index))),
    ]
    print(f"{'call':<22} {'boxes.py 15 yaw':>16} {'obstacles 15 yaw':>17} {'ratio':>6} "
          f"{'obstacles MBM 10+4':>19}")
    for label, old_call, new_call in rows:
        general = (lambda: signed_distance_gradient(pair_points, mbm, mbm_index)) if (
            label.startswith("sparse")) else new_call(mbm)
        old, new, general = _medians_us([old_call(old_boxes), new_call(new_boxes), general],
                                        args.repeats)
        print(f"{label:<22} {old:>13.1f} us {new:>14.1f} us {new / old:>6.2f} {general:>16.1f} us")


if __name__ == "__main__":
    main()
