"""``python -m toolbox.manipulation.library SCENARIO --run DIR --out LIBRARY.json``: learn a
seed library from the complete planner's solutions of a finished run's training problems.

It reads the run's store (training environments only, never test ones) and writes the file
that a scenario names in ``seeds.library_file``; see :mod:`toolbox.manipulation.seeds.data`
for what the library holds. Exit status 0 when the file was written, 2 on bad input (one line).
"""

from __future__ import annotations

import sys
from pathlib import Path

from toolbox import cli
from toolbox.manipulation.seeds.data import learn, save


def training_solutions(scenario_path: str, run_dir: str):
    """``(q_start, q_goal, path)`` of every training environment the complete planner solved in
    the run's store, and the robot's joint names."""
    from toolbox.evaluation import evaluation_key
    from toolbox.manipulation.seeds.library import FALLBACK
    from toolbox.registry import build_domain
    from toolbox.scenario.loading import load_scenario
    from toolbox.store import Store

    scenario = load_scenario(scenario_path)
    domain = build_domain(scenario.domain, scenario.random_seed)
    key = evaluation_key(scenario, domain)
    solved = []
    with Store(Path(run_dir) / "store.sqlite") as store:
        for index in sorted(store.have(key, "train", [FALLBACK])):
            record = store.get(key, "train", index, with_arrays=True)
            j = record.action_ids.index(FALLBACK)
            if record.success[j]:
                env = domain.environment("train", index, None)
                solved.append((env.q_start, env.q_goal, record.arrays[FALLBACK]["trajectory"]))
    return solved, domain._kin.joint_names, scenario


def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m toolbox.manipulation.library", __doc__, [
        "python -m toolbox.manipulation.library scenarios/mbm_panda.yaml --run reports/mbm_panda "
        "--out scenarios/libraries/mbm_panda_rrt30.json"], {0: "the library file is written", 2: cli.BAD_INPUT})
    parser.add_argument("scenario", help="the scenario of the finished run")
    parser.add_argument("--run", required=True, help="the run's output folder (its store.sqlite)")
    parser.add_argument("--out", required=True, type=Path, help="the library file to write (.json)")
    parser.add_argument("--seeds", type=int, default=30, help="seeds in the library (clusters)")
    parser.add_argument("--knots", type=int, default=5, help="residual knots along each path")
    args = parser.parse_args(argv)
    from toolbox.scenario.model import ScenarioError

    try:
        solved, names, scenario = training_solutions(args.scenario, args.run)
        fractions, centres, sizes = learn(solved, args.seeds, args.knots)
    except (ScenarioError, ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    save(args.out, fractions, centres, sizes, names,
         {"scenario": scenario.name, "digest": scenario.digest(), "solved_training": len(solved)})
    print(f"{args.out}: {args.seeds} seeds from {len(solved)} solved training problems "
          f"(largest cluster {sizes[0]}, smallest {sizes[-1]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
