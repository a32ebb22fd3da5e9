"""The main job: ``python -m toolbox.run SCENARIO.yaml``.

Loads and validates the scenario, evaluates every library action on every environment
(in parallel, resuming from the store), fits and tests every method, and writes
``results.json``, ``index.html`` and the domain's pictures and recordings to the output folder
(default ``reports/<scenario name>/``). Exit status 0 on success, 2 on bad input (one line,
no traceback).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from toolbox.scenario import ScenarioError, load_scenario


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m toolbox.run", description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", type=Path, help="scenario YAML file")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: reports/<scenario name>/)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes for evaluation (default: scenario's, else all cores; "
                             "1 = in process)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="Dask scheduler address, e.g. tcp://host:8786 (overrides --workers)")
    parser.add_argument("--fresh", action="store_true",
                        help="ignore stored evaluations and evaluate everything again")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    return parser


def _setup_logging(out_dir: Path, verbose: bool) -> None:
    logger = logging.getLogger("toolbox")
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    handler = logging.FileHandler(out_dir / "run.log", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logger.addHandler(handler)
    console = logging.StreamHandler(sys.stderr)
    console.setLevel(logging.INFO if verbose else logging.WARNING)
    console.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    logger.addHandler(console)


def _summary(results: dict) -> str:
    n = results["sizes"]["slots"]
    lines = [f"{'method':34s} {'failures@N':>10s} {'best cost@N':>12s} {'f@N':>7s}"]
    for name, m in results["methods"].items():
        s = m["slots"]
        fails = s.get("failures", {}).get("mean", [None] * n)[-1]
        lines.append(f"{name[:34]:34s} {('%.0f' % fails) if fails is not None else '-':>10s} "
                     f"{s['best_cost']['mean'][-1]:12.4g} {s['value']['mean'][-1]:7.4f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.workers is not None and args.workers < 1:
        print(f"--workers must be >= 1; found {args.workers}", file=sys.stderr)
        return 2
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    out_dir = args.out or Path("reports") / scenario.name
    out_dir.mkdir(parents=True, exist_ok=True)
    _setup_logging(out_dir, args.verbose)
    log = logging.getLogger("toolbox")
    log.info("scenario %s (%s), output %s", scenario.name, args.scenario, out_dir)
    from toolbox import pipeline
    from toolbox.report import write_report

    try:
        results = pipeline.run(scenario, out_dir, workers=args.workers, scheduler=args.scheduler,
                               fresh=args.fresh)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    except pipeline.EvaluationError as exc:
        print(f"{args.scenario}: evaluation stopped: {exc} (finished environments are kept in "
              f"{out_dir / 'store.sqlite'})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished evaluations are in the store; run again to resume",
              file=sys.stderr)
        return 130
    report = write_report(out_dir, results)
    log.info("report written to %s", report)
    print(_summary(results))
    print(f"\nreport: {report}\nresults: {out_dir / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
