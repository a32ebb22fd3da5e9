"""Large MoveIt planning scenes: how long a query takes to load and select, by scene size.

For scenes of ``--sizes`` primitives (boxes, cylinders and spheres turned about any axis, in a
ring around the arm's base, written in MotionBenchMaker's layout by the tests' generator), one
query each with a saved model, on one core: reading the two files (the YAML and every value),
building the scene and checking its start and goal (the query's environment), the features and
the method's list (``--select-only``), and, when ``--full`` is at least the size, the scene's
whole checker model (what an evaluation needs). ``--old`` times the whole model the way the
code before built every scene (each obstacle added to the robot-only model one by one) for the
sizes up to it. A size over the reader's cap prints its one-line refusal.

    python -m toolbox.run SCENARIO.yaml --out /tmp/run   # e.g. the iiwa problems of the tests
    python benchmarks/moveit_scale.py /tmp/run/model REQUEST.yaml [--sizes 250 1000 5000]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path, help="a run's model folder")
    parser.add_argument("request", type=Path, help="a motion-plan request for the model's robot")
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 1000, 5000])
    parser.add_argument("--full", type=int, default=1000, help="build the whole model up to this size")
    parser.add_argument("--old", type=int, default=250, help="time the shape-by-shape model up to this size")
    args = parser.parse_args()
    import toolbox
    from tests.test_moveit_scale import write_scene
    from toolbox.datasets import read_problem
    from toolbox.manipulation.robot import plant as robot

    planner = toolbox.load(args.model)
    domain = planner.domain
    step, robot_config = domain.config.dense_check_step_rad, domain.config.robot
    with tempfile.TemporaryDirectory() as folder:
        for n in args.sizes:
            scene = write_scene(Path(folder) / f"scene{n}.yaml", n)
            t0 = time.perf_counter()
            try:
                read_problem(scene, args.request)
            except ValueError as error:
                print(f"{n:6d} primitives: refused in {time.perf_counter() - t0:.2f} s: {error}")
                continue
            t1 = time.perf_counter()
            environment = domain.query_environment([str(scene), str(args.request)])
            t2 = time.perf_counter()
            listed = planner.select(environment)
            t3 = time.perf_counter()
            line = (f"{n:6d} primitives: files read {t1 - t0:5.2f} s; query (read, scene, start and goal "
                    f"checked) {t2 - t1:5.2f} s + select {t3 - t2:5.2f} s = {t3 - t1:5.2f} s "
                    f"({', '.join(listed)})")
            if n <= args.full:
                t0 = time.perf_counter()
                domain.scene_model(environment)
                line += f"; whole model {time.perf_counter() - t0:5.2f} s"
            if n <= args.old:
                t0 = time.perf_counter()
                robot.load_scene(robot.build_scene_model(None, step, robot_config), environment.to_sdf())
                line += f", shape by shape (before) {time.perf_counter() - t0:5.2f} s"
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    sys.exit(main())
