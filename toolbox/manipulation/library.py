"""``python -m toolbox.manipulation.library SCENARIO --out LIBRARY.json``: learn a seed library
from the complete planner's solutions of a scenario's training problems.

Without ``--run`` it plans them itself: RRTConnect with proven edges, budgeted by collision
queries and seeded per problem exactly as a run's ``rrt_connect`` reference action (its
solutions through the same post-processing and certificate), on the scenario's training
problems only, in parallel over ``--workers`` processes. With ``--run DIR`` it reads the
solutions a finished run stored instead (training environments only, never test ones; the
run must have evaluated the fallback). Either way it writes the file that a scenario names in
``seeds.library_file``; see :mod:`toolbox.manipulation.seeds.data` for what the library holds.
Exit status 0 when the file was written, 2 on bad input (one line).
"""

from __future__ import annotations

import sys
from pathlib import Path

from toolbox import cli
from toolbox.workload import worker_count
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


_PLANNING: tuple[str, object, object] | None = None


def _without_library(data: dict) -> None:
    """A scenario's data with its seed library left out (the file this command may be about to
    write): the complete planner and the problems do not depend on the seeds."""
    seeds = (data.get("domain") or {}).get("seeds")
    if isinstance(seeds, dict) and seeds.get("library_file") is not None:
        seeds["library_file"] = None
        seeds["n_direct"] = max(1, int(seeds.get("n_direct") or 0))


def planning_scenario(scenario_path: str):
    """The scenario as the complete planner needs it (:func:`_without_library`)."""
    from toolbox.scenario.loading import load_scenario

    return load_scenario(scenario_path, edit=_without_library)


def _solve(scenario_path: str, index: int):
    """``(index, q_start, q_goal, path or None)``: the complete planner on training problem
    ``index`` (a worker's unit of work; the domain is built once per process)."""
    global _PLANNING
    from toolbox.evaluation import environment_seed
    from toolbox.registry import build_domain

    if _PLANNING is None or _PLANNING[0] != scenario_path:
        scenario = planning_scenario(scenario_path)
        _PLANNING = (scenario_path, scenario, build_domain(scenario.domain, scenario.random_seed))
    _, scenario, domain = _PLANNING
    env = domain.environment("train", index, environment_seed(scenario.random_seed, "train", index))
    evaluation = domain.evaluate_fallback(env, report_measures=False)
    path = evaluation.arrays["trajectory"] if evaluation.success else None
    return index, env.q_start, env.q_goal, path


def planned_solutions(scenario_path: str, workers: int | None = None):
    """The complete planner's solutions of every training problem of the scenario, planned
    here (in training order), and the robot's joint names."""
    from concurrent.futures import as_completed

    from toolbox.parallel import make_executor
    from toolbox.progress import bar, progress_on_stdout
    from toolbox.registry import build_domain

    scenario = planning_scenario(scenario_path)
    domain = build_domain(scenario.domain, scenario.random_seed)
    if not hasattr(domain, "evaluate_fallback"):
        raise ValueError(f"{scenario_path}: domain {scenario.domain.kind!r} has no complete planner to learn from")
    found = {}
    progress_on_stdout()
    with make_executor(min(workers or 0, scenario.train) or None) as executor:
        futures = [executor.submit(_solve, str(scenario_path), i) for i in range(scenario.train)]
        for future in bar(as_completed(futures), total=len(futures), desc="planning training problems",
                          unit="problem"):
            index, q_start, q_goal, path = future.result()
            if path is not None:
                found[index] = (q_start, q_goal, path)
    return [found[i] for i in sorted(found)], domain._kin.joint_names, scenario


def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m toolbox.manipulation.library", __doc__, [
        "python -m toolbox.manipulation.library scenarios/mbm_ur5.yaml --out scenarios/libraries/mbm_ur5_rrt30.json",
        "python -m toolbox.manipulation.library scenarios/mbm_panda_paper_seeds.yaml --run reports/mbm_panda_paper_seeds "
        "--out scenarios/libraries/mbm_panda_rrt30.json"], {0: "the library file is written", 2: cli.BAD_INPUT})
    parser.add_argument("scenario", help="the scenario whose training problems the library learns from")
    parser.add_argument("--run", default=None,
                        help="a finished run's output folder (its store.sqlite) to read the solutions from "
                             "instead of planning them")
    parser.add_argument("--workers", type=worker_count, default=None,
                        help="processes planning the training problems (default: all cores)")
    parser.add_argument("--out", required=True, type=Path, help="the library file to write (.json)")
    parser.add_argument("--seeds", type=int, default=30, help="seeds in the library (clusters)")
    parser.add_argument("--knots", type=int, default=5, help="residual knots along each path")
    args = parser.parse_args(argv)
    from toolbox.scenario.model import ScenarioError

    try:
        solved, names, scenario = (planned_solutions(args.scenario, args.workers) if args.run is None
                                   else training_solutions(args.scenario, args.run))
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
