"""``python -m toolbox.plan MODEL_DIR [FILE ...]``: answer one query with a run's saved model.

Loads ``MODEL_DIR`` (the ``model/`` folder a run writes) and builds the query's environment:
from FILEs when given (for the arm: a MoveIt planning scene and a motion-plan request, e.g. a
MotionBenchMaker problem, with ``--start``/``--goal`` to override the request's; or one
SDFormat / model-directive scene file with ``--start`` and ``--goal``), else
environment ``--index`` K of a split of the scenario it was trained by (default: test). Prints
the method's list, the actions tried in order until one succeeded, where it succeeded, and the
timings; ``--meshcat out.html`` also writes a recording of the query. Exit status 0 when an
action succeeded, 1 when none did, 2 on bad input (one line).
"""

from __future__ import annotations

import argparse
import sys


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m toolbox.plan", description=__doc__.split("\n\n")[0])
    parser.add_argument("model", help="a run's model folder, e.g. reports/quickstart_manipulation/model")
    parser.add_argument("files", nargs="*", help="the query's files (the arm: SCENE.yaml REQUEST.yaml, or SCENE.sdf / SCENE.dmd.yaml with --start and --goal)")
    parser.add_argument("--start", type=_floats, default=None, help="start joints, comma-separated (--start=-0.1,... when the first is negative)")
    parser.add_argument("--goal", type=_floats, default=None, help="goal joints, comma-separated")
    parser.add_argument("--meshcat", default=None, metavar="OUT.html", help="write a recording of the query")
    parser.add_argument("--index", type=int, default=0, help="environment index (default 0)")
    parser.add_argument("--split", choices=("train", "test"), default="test")
    parser.add_argument("--budget", type=int, default=None, help="actions to list (default: the run's N)")
    parser.add_argument("--method", default=None, help="method name (default: the first learned one)")
    parser.add_argument("--select-only", action="store_true", help="list the actions, evaluate none")
    parser.add_argument("--no-postprocess", action="store_true", help="return the certified optimizer output, without shortcuts and timing (domains with a post-processing stage)")
    args = parser.parse_args(argv)
    from toolbox.domain import QueriesFromFiles
    from toolbox.model import load

    try:
        planner = load(args.model, args.method)
        planner._budget(args.budget)
        if args.files or args.start is not None or args.goal is not None:
            if not isinstance(planner.domain, QueriesFromFiles):
                raise ValueError(f"the {planner.scenario.domain.kind} domain takes no query files; use --index")
            environment = planner.domain.query_environment(args.files, args.start, args.goal)
            where = " ".join(args.files)
        else:
            size = planner.scenario.train if args.split == "train" else planner.scenario.test
            if not 0 <= args.index < size:
                raise ValueError(f"--index must be in [0, {size}) for the {args.split} split; found {args.index}")
            environment = planner.environment(args.split, args.index)
            where = f"{args.split} environment {args.index}"
        if args.select_only:
            print(f"{planner.name}: {', '.join(planner.select(environment, args.budget))}")
            return 0
        result = planner.plan(environment, args.budget, postprocess=not args.no_postprocess)
        if args.meshcat:
            if not isinstance(planner.domain, QueriesFromFiles):
                raise ValueError(f"the {planner.scenario.domain.kind} domain records no queries")
            print(f"recording: {planner.domain.record_query(environment, result, args.meshcat)}")
    except (ValueError, OSError) as exc:
        print(" ".join(str(exc).split()), file=sys.stderr)
        return 2
    t = result.timings
    print(f"{planner.name}, {where}: listed {', '.join(result.actions)}")
    print(f"tried {', '.join(result.tried)}: " + (f"{result.action} succeeded"
          + (f" (cost {result.evaluation.cost:.4g})" if result.evaluation else "") if result.success
          else "none succeeded"))
    print(f"features {1e3 * t['features_s']:.2f} ms, prediction {1e3 * t['predict_s']:.2f} ms, "
          f"evaluation {1e3 * t['evaluate_s']:.1f} ms, total {1e3 * t['total_s']:.1f} ms")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
