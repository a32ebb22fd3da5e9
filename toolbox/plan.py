"""``python -m toolbox.plan MODEL_DIR [FILE ...]``: answer one query with a run's saved model.

Loads ``MODEL_DIR`` (the ``model/`` folder a run writes) and builds the query's environment:
from FILEs when given (for the arm: a MoveIt planning scene and a motion-plan request, e.g. a
MotionBenchMaker problem, with ``--start``/``--goal`` to override the request's; or one
SDFormat / model-directive scene file with ``--start`` and ``--goal``), else
environment ``--index`` K of a split of the scenario it was trained by (default: test). Prints
the method's list, the actions tried with their costs (until the first success, or with
``--mode best`` all of them for the cheapest success), which one answered, the timed
trajectory's duration and the timings. When every listed action fails, the scenario's
fallback planner answers (``--no-fallback`` turns it off). ``--out traj.npz`` writes the
answer: ``times_s``, ``positions``, ``velocities`` (the certified path timed), ``path`` (the
certified path) and ``action``; ``--meshcat out.html`` writes a recording of the query.
"""

from __future__ import annotations

import argparse
import sys

from toolbox.plan_result import PLAN_MODES

EPILOG = """example:
  python -m toolbox.plan reports/mbm_panda/model scene0007.yaml request0007.yaml \\
      --mode best --out traj.npz

exit status:
  0  an action (or the fallback) succeeded
  1  none succeeded
  2  bad input (one line on stderr; nothing written)
"""


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m toolbox.plan", description=__doc__.split("\n\n")[0],
                                     epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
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
    parser.add_argument("--mode", choices=PLAN_MODES, default="first", help="first: stop at the first success (default); best: try every listed action, keep the cheapest success")
    parser.add_argument("--no-fallback", action="store_true", help="do not run the fallback planner (the arm's: RRTConnect) when every listed action fails")
    parser.add_argument("--out", default=None, metavar="TRAJ.npz", help="write the answer: times_s, positions, velocities, path, action")
    args = parser.parse_args(argv)
    from toolbox.domain import QueriesFromFiles, QueryEvaluation
    from toolbox.model import load

    try:
        out = _out_path(args.out)
        planner = load(args.model, args.method)
        planner._budget(args.budget)
        if out is not None and not isinstance(planner.domain, QueryEvaluation):
            raise ValueError(f"--out: the {planner.scenario.domain.kind} domain returns no certified path to write")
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
        result = planner.plan(environment, args.budget, mode=args.mode, fallback=not args.no_fallback,
                              postprocess=not args.no_postprocess)
        if out is not None and result.success:
            _write_answer(out, result)
        if args.meshcat:
            if not isinstance(planner.domain, QueriesFromFiles):
                raise ValueError(f"the {planner.scenario.domain.kind} domain records no queries")
            print(f"recording: {planner.domain.record_query(environment, result, args.meshcat)}")
    except (ValueError, OSError) as exc:
        print(" ".join(str(exc).split()), file=sys.stderr)
        return 2
    t = result.timings
    unit = getattr(planner.domain, "report_wording", {}).get("cost_unit", "")
    unit = f" {unit}" if unit else ""
    print(f"{planner.name}, {where}: listed {', '.join(result.actions)}")
    print("tried " + ", ".join(f"{a} (cost {c:.4g}{unit}" + (")" if ok else ", failed)")
                               for a, c, ok in zip(result.tried, result.costs, result.succeeded)))
    if result.success:
        how = "the fallback" if result.fallback else ("the cheapest success" if args.mode == "best"
                                                      else "the first success")
        print(f"{result.action} succeeded ({how}): cost {result.evaluation.cost:.4g}{unit}"
              + (f", duration {result.duration_s:.3g} s" if result.duration_s is not None else ""))
        if out is not None:
            print(f"wrote {out}")
    else:
        print("none succeeded")
    print(f"features {1e3 * t['features_s']:.2f} ms, prediction {1e3 * t['predict_s']:.2f} ms, "
          f"evaluation {1e3 * t['evaluate_s']:.1f} ms, total {1e3 * t['total_s']:.1f} ms")
    return 0 if result.success else 1


def _out_path(text: str | None):
    """The answer's file: an .npz in an existing folder (checked before anything is planned)."""
    from pathlib import Path

    if text is None:
        return None
    path = Path(text)
    if path.suffix != ".npz":
        raise ValueError(f"--out: {text}: the answer is written as .npz (name it e.g. traj.npz)")
    if not path.parent.is_dir():
        raise ValueError(f"--out: {text}: the folder {path.parent} does not exist")
    if path.is_dir():
        raise ValueError(f"--out: {text}: is a folder")
    return path


def _write_answer(path, result) -> None:
    import io

    import numpy as np

    from toolbox.files import atomic_write_bytes

    buffer = io.BytesIO()
    np.savez(buffer, times_s=result.times_s, positions=result.positions,
             velocities=result.velocities, path=result.path, action=np.array(result.action))
    atomic_write_bytes(path, buffer.getvalue())


if __name__ == "__main__":
    sys.exit(main())
