"""The main job: ``python -m toolbox.run SCENARIO.yaml``.

Loads and validates the scenario, evaluates every library action on every environment
(in parallel, resuming from the store), fits and tests every method, and writes
``results.json``, ``index.html``, ``model/`` and the domain's pictures and recordings to the
output folder (default ``reports/<scenario name>/``). Exit status 0 on success; 2 on bad input,
a lost worker or scheduler, or an output folder another run is writing (one line per
problem, no traceback, nothing written for bad input); 1 on an internal error (one line, the
traceback in ``run.log``); 130 when interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import re
import socket
import sys
from pathlib import Path

from toolbox.scenario import ScenarioError, load_scenario
from toolbox.workload import MAX_WORKERS


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m toolbox.run", description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", type=Path, help="scenario YAML file")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: reports/<scenario name>/)")
    parser.add_argument("--workers", type=int, default=None,
                        help=f"worker processes for evaluation, 1 to {MAX_WORKERS} (default: "
                             "scenario's, else all cores; 1 = in process; never more than tasks)")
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


def _output_folder(out_dir: Path) -> str | None:
    """Why ``out_dir`` cannot hold a run's output (None when it can); creates nothing."""
    for parent in [out_dir, *out_dir.parents]:
        if parent.exists():
            if not parent.is_dir():
                return f"--out {out_dir}: {parent} is a file, not a folder"
            if not os.access(parent, os.W_OK | os.X_OK):
                return f"--out {out_dir}: {parent} is not writable"
            return None
    return None


def _scheduler_address(address: str) -> str | None:
    """Why a Dask scheduler address is unusable (None when it answers)."""
    match = re.fullmatch(r"(?:(tcp|tls)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.-]+):(\d{1,5})", address)
    if match is None:
        return f"--scheduler {address!r}: expected tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)"
    host, port = match.group(2).strip("[]"), int(match.group(3))
    if not 0 < port < 65536:
        return f"--scheduler {address!r}: port must be in 1..65535"
    try:
        socket.create_connection((host, port), timeout=5).close()
    except OSError as exc:
        return f"--scheduler {address!r}: no scheduler answers there ({exc.strerror or exc})"
    return None


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        print(f"--workers must be in [1, {MAX_WORKERS}]; found {args.workers}", file=sys.stderr)
        return 2
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    out_dir = args.out or Path("reports") / scenario.name
    problem = _output_folder(out_dir) or (args.scheduler and _scheduler_address(args.scheduler))
    if problem:
        print(problem, file=sys.stderr)
        return 2
    from toolbox import pipeline
    from toolbox.store import RunLock, StoreLocked

    try:
        domain = pipeline.prepare(scenario)  # every check that needs the domain; writes nothing
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    with contextlib.ExitStack() as held:
        try:
            held.enter_context(RunLock(out_dir))  # creates out_dir; one run per folder
        except StoreLocked as exc:
            print(exc, file=sys.stderr)
            return 2
        return _run(args, scenario, domain, out_dir)


def _run(args, scenario, domain, out_dir: Path) -> int:
    from toolbox import pipeline
    from toolbox.parallel import WorkerLost
    from toolbox.report import write_report
    from toolbox.report.summary import terminal_summary

    _setup_logging(out_dir, args.verbose)
    log = logging.getLogger("toolbox")
    log.info("scenario %s (%s), output %s", scenario.name, args.scenario, out_dir)
    try:
        results = pipeline.run(scenario, out_dir, workers=args.workers, scheduler=args.scheduler,
                               fresh=args.fresh, domain=domain)
        report = write_report(out_dir, results)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    except (pipeline.EvaluationError, WorkerLost) as exc:
        print(f"{args.scenario}: evaluation stopped: {_one_line(str(exc))} (finished environments "
              f"are kept in {out_dir / 'store.sqlite'})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished evaluations are in the store; run again to resume",
              file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug: one line here, the traceback in run.log
        log.exception("internal error")
        print(f"internal error: {type(exc).__name__}: {_one_line(str(exc))} (traceback in "
              f"{out_dir / 'run.log'}; finished evaluations are kept in the store)", file=sys.stderr)
        return 1
    log.info("report written to %s", report)
    print(terminal_summary(results))
    print(f"\nreport: {report}\nresults: {out_dir / 'results.json'}")
    return 0


def _one_line(text: str, limit: int = 200) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


if __name__ == "__main__":
    sys.exit(main())
