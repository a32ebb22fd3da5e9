"""``python -m toolbox.report DIR [--scenario FILE]``: regenerate DIR/index.html from
DIR/results.json; the page says it was re-rendered, when and by which code.

``--scenario FILE`` takes the paper's claims (``report.paper``, :mod:`toolbox.scenario.claims`)
from FILE instead of the scenario recorded in results.json, for results that predate them:
FILE must be the run's own scenario: its hash (which leaves ``report.paper`` out) equal to
results.json's, or, when the models gained fields since the run, no value of FILE other than
its ``report.paper`` different from the scenario results.json recorded. Each warning of the paper table (a written verdict the numbers do not
support, a quantity results.json does not carry) is printed as one line on stderr.

Exit status 0 with the page's path; 2 with one line when DIR holds no readable, complete
results file (missing, a folder or a FIFO, over 1 GiB, not UTF-8, not JSON, nested deeper than
64 levels, or without the keys a report needs),
or the located problems of a bad or foreign FILE.
"""

from __future__ import annotations

import datetime as _dt
import json
import sys
from pathlib import Path

from toolbox import cli
from toolbox.report.html import write_report
from toolbox.report.paper import paper_rows, with_claims
from toolbox.safe_files import MAX_JSON_DEPTH, FileProblem, json_depth, read_bytes
from toolbox.version import code_version

REQUIRED = ("schema", "scenario", "sizes", "action_ids", "objective", "methods")
"""Top-level keys every results.json written by ``toolbox.run`` has."""
MAX_RESULTS_BYTES = 1 << 30
"""Largest results.json read (the paper's navigation run writes 3 MB)."""


def _results(path: Path) -> dict:
    try:
        data = read_bytes(path, MAX_RESULTS_BYTES, "results file")
        text = data.decode("utf-8")
    except FileProblem as problem:
        if problem.missing:
            raise ValueError(f"{path}: not found (run `python -m toolbox.run SCENARIO.yaml` first)") from None
        raise ValueError(str(problem)) from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    if (depth := json_depth(data)) > MAX_JSON_DEPTH:
        raise ValueError(f"{path}:1:1: not a toolbox results file (nested {depth} levels deep)")
    try:
        results = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from None
    if not isinstance(results, dict):
        raise ValueError(f"{path}:1:1: not a toolbox results file (the top level is not an object)")
    missing = [key for key in REQUIRED if key not in results]
    if missing:
        raise ValueError(f"{path}:1:1: not a complete toolbox results file (missing {', '.join(missing)})")
    return results


def claims_from(scenario_file: Path, results: dict, path: Path) -> tuple[dict, object]:
    """``results`` with the paper's claims of ``scenario_file``, if it is the run's scenario."""
    from toolbox.scenario.loading import (
        load_scenario,  # the registry's config models, on demand
    )

    scenario = load_scenario(scenario_file)
    if scenario.digest() != results["scenario"].get("hash"):
        here = scenario.model_dump(mode="json")
        here["report"].pop("paper", None)
        conflict = _conflict(here, results["scenario"].get("settings") or {}, [])
        if conflict:
            raise ValueError(f"{scenario_file}:1:1: not the scenario of {path}: {conflict} "
                             "(only its report.paper block may differ)")
    return with_claims(results, scenario.report.paper), scenario


def _conflict(here, ran, keys: list) -> str | None:
    """The first key whose value differs between the two scenarios, ``None`` if none does;
    keys that only one side has (fields added to the models since the run) are left out."""
    if isinstance(here, dict) and isinstance(ran, dict):
        for key in [k for k in here if k in ran]:
            if (found := _conflict(here[key], ran[key], keys + [key])) is not None:
                return found
        return None
    if isinstance(here, list) and isinstance(ran, list) and len(here) == len(ran):
        return next((f for i, (a, b) in enumerate(zip(here, ran)) if (f := _conflict(a, b, keys + [i]))), None)
    if here != ran:
        return f"{'.'.join(map(str, keys))} is {json.dumps(here)[:60]} here, {json.dumps(ran)[:60]} in the run"
    return None


def _located(scenario, warning: str) -> str:
    """``FILE:LINE:COL: key: message`` for a warning ``key: message`` of ``scenario``'s claims."""
    from toolbox.scenario.loading import scenario_error

    key, message = warning.split(": ", 1)
    loc = tuple(int(p) if p.isdigit() else p for p in key.split("."))
    return str(scenario_error(scenario, loc, message))


def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m toolbox.report", __doc__, ["python -m toolbox.report reports/mbm_panda"],
                        {0: "DIR/index.html written", 2: "bad input: a missing, hostile or corrupt results.json (one line)"})
    parser.add_argument("directory", type=Path, help="output folder of a run (holds results.json)")
    parser.add_argument("--scenario", type=Path, metavar="FILE",
                        help="take the paper's claims (report.paper) from this scenario file, the run's own")
    args = parser.parse_args(argv)
    path = args.directory / "results.json"
    try:
        results = _results(path)
        scenario = None
        if args.scenario is not None:
            results, scenario = claims_from(args.scenario, results, path)
        today = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d")
        page = write_report(args.directory, results, {"date": today, "code": code_version()})
        for row in paper_rows(results):
            for warning in row["warnings"]:
                line = _located(scenario, warning) if scenario else f"{path}: scenario.settings.{warning}"
                print(f"warning: {line}", file=sys.stderr)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    except (KeyError, TypeError, IndexError) as exc:
        print(f"{path}:1:1: not a complete toolbox results file ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return 2
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
