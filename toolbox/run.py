"""The main job: ``python -m toolbox.run SCENARIO.yaml``.

Loads and validates the scenario, evaluates every library action on every environment
(in parallel, resuming from the store), fits and tests every method, and writes
``results.json``, ``index.html``, ``model/`` and the domain's pictures and recordings to the
output folder (default ``reports/<scenario name>/``). Exit status 0 on success; 2 on bad input,
a lost worker or scheduler, an output folder it cannot write (``/proc/x``, a file, a device, an
earlier run's files that are not regular files) or one another run is writing (one line per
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
import sqlite3
import stat
import sys
import tempfile
import traceback
from pathlib import Path

from toolbox import cli
from toolbox.safe_files import file_kind
from toolbox.scenario.model import ScenarioError
from toolbox.scenario.loading import load_scenario
from toolbox.store import LOCK_NAME
from toolbox.workload import MAX_WORKERS


def _parser() -> argparse.ArgumentParser:
    parser = cli.parser("python -m toolbox.run", __doc__, [
        "python -m toolbox.run scenarios/quickstart_manipulation.yaml",
        "python -m toolbox.run scenarios/mbm_panda.yaml --out /tmp/mbm --workers 2",
        "python -m toolbox.run scenarios/navigation_paper.yaml --scheduler tcp://host:8786"],
        {0: "the run finished; its report is written", 1: "internal error: one line, the traceback in DIR/run.log",
         2: cli.BAD_INPUT, 130: "interrupted (finished evaluations stay in the store)"})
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


class _LogFile(logging.FileHandler):
    """``run.log``: a record it cannot write (a full disk) is remembered, not printed."""

    def __init__(self, path: Path) -> None:
        super().__init__(path, encoding="utf-8")
        self.failed = False

    def handleError(self, record: logging.LogRecord) -> None:
        self.failed = True


class _ConsoleLine(logging.Formatter):
    """``LEVEL: message``: a record's traceback goes to ``run.log`` only."""

    def format(self, record: logging.LogRecord) -> str:
        return f"{record.levelname}: {record.getMessage()}"


_FILE_ONLY = {"file_only": True}
"""``extra`` of a record for ``run.log`` alone (the internal error's traceback)."""


def _setup_logging(out_dir: Path, verbose: bool) -> _LogFile:
    logger = logging.getLogger("toolbox")
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    # only these handlers: Drake's Python log sink calls logging.basicConfig() at its first
    # message (a parser warning), and a root handler would repeat every line on stderr
    logger.propagate = False
    handler = _LogFile(out_dir / "run.log")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logger.addHandler(handler)
    console = logging.StreamHandler(sys.stderr)
    console.setLevel(logging.INFO if verbose else logging.WARNING)
    console.setFormatter(_ConsoleLine())
    console.addFilter(lambda record: not getattr(record, "file_only", False))
    logger.addHandler(console)
    if not verbose:  # progress lines (off a terminal) on stdout: a piped run shows it is alive
        progress = logging.StreamHandler(sys.stdout)
        progress.addFilter(lambda record: getattr(record, "progress", False))
        progress.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(progress)
    return handler


RUN_FILES = ("store.sqlite", "store.sqlite-wal", "store.sqlite-shm", LOCK_NAME, "run.log",
             "results.json", "index.html")
"""Files a run writes in its output folder: where they exist they must be regular files."""
SQLITE_HEADER = b"SQLite format 3\x00"


def _output_folder(out_dir: Path) -> str | None:
    """Why ``out_dir`` cannot hold a run's output (None when it can); leaves nothing behind.

    The nearest folder of ``out_dir`` that exists (itself or a parent) must be a folder in
    which a folder can be created (tried: a pseudo-filesystem such as ``/proc`` or ``/sys``
    says yes to ``access`` but refuses), and the files of an earlier run must be regular files.
    """
    for parent in [out_dir, *out_dir.parents]:
        try:
            mode = os.stat(parent).st_mode
        except (FileNotFoundError, NotADirectoryError):  # a file above is named below
            continue
        except (OSError, ValueError) as exc:
            return f"--out {out_dir}: cannot use {parent} ({getattr(exc, 'strerror', None) or exc})"
        if not stat.S_ISDIR(mode):
            return f"--out {out_dir}: {parent} is {file_kind(mode)}, not a folder"
        if not os.access(parent, os.W_OK | os.X_OK):
            return f"--out {out_dir}: {parent} is not writable"
        try:
            os.rmdir(tempfile.mkdtemp(prefix=".toolbox-probe-", dir=parent))
        except OSError as exc:
            return f"--out {out_dir}: cannot create a folder in {parent} ({exc.strerror or exc})"
        for name in RUN_FILES if parent == out_dir else ():
            try:
                mode = os.stat(out_dir / name).st_mode
            except FileNotFoundError:
                continue
            except OSError as exc:
                return f"--out {out_dir}: cannot use {out_dir / name} ({exc.strerror or exc})"
            if not stat.S_ISREG(mode):
                return f"--out {out_dir}: {out_dir / name} is {file_kind(mode)}, not a regular file"
        return _store_problem(out_dir / "store.sqlite") if parent == out_dir else None
    return None


def _store_problem(path: Path) -> str | None:
    """Why an earlier run's store is no SQLite database (None if there is none or it is one,
    or it is empty, as SQLite leaves a new one); reads its first 16 bytes, writes nothing."""
    try:
        with open(path, "rb") as handle:
            header = handle.read(len(SQLITE_HEADER))
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"--out {path.parent}: cannot read {path} ({exc.strerror or exc})"
    if header and header != SQLITE_HEADER:
        return f"--out {path.parent}: {path} is not an evaluation store (not an SQLite database)"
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
    try:
        return _main(args)
    except KeyboardInterrupt:  # before the evaluation started (it has its own message)
        print("interrupted: nothing was evaluated", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug before the output folder has a run.log
        if args.verbose:
            traceback.print_exc()
        print(f"internal error: {type(exc).__name__}: {_one_line(str(exc))} (run with -v for the "
              "traceback)", file=sys.stderr)
        return 1


def _main(args: argparse.Namespace) -> int:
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
    from toolbox.store import RunLock, Store, StoreLocked

    try:
        domain = pipeline.prepare(scenario)  # every check that needs the domain; writes nothing
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    with contextlib.ExitStack() as held:
        try:
            held.enter_context(RunLock(out_dir))  # creates out_dir; one run per folder
            Store(out_dir / "store.sqlite").close()  # the store opens (a new one or the last run's)
            log_file = _setup_logging(out_dir, args.verbose)
        except StoreLocked as exc:
            print(exc, file=sys.stderr)
            return 2
        except (OSError, sqlite3.DatabaseError) as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            print(f"--out {out_dir}: cannot write the run's files there ({reason})", file=sys.stderr)
            return 2
        return _run(args, scenario, domain, out_dir, log_file)


def _run(args, scenario, domain, out_dir: Path, log_file: _LogFile) -> int:
    from toolbox import pipeline
    from toolbox.parallel import WorkerLost
    from toolbox.report import write_report
    from toolbox.report.terminal import terminal_summary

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
    except Exception as exc:  # noqa: BLE001 - a bug or a full disk: one line, the traceback in run.log
        log.error("internal error", exc_info=True, extra=_FILE_ONLY)
        where = (f"see {out_dir / 'run.log'} for the traceback" if not log_file.failed
                 else f"its traceback could not be written to {out_dir / 'run.log'}")
        print(f"internal error: {type(exc).__name__}: {_one_line(str(exc))} ({where}; finished "
              f"evaluations are kept in {out_dir / 'store.sqlite'})", file=sys.stderr)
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
