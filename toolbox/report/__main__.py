"""``python -m toolbox.report DIR``: regenerate DIR/index.html from DIR/results.json.

Exit status 0 with the page's path; 2 with one line when DIR holds no readable, complete
results file (missing, a folder, not UTF-8, not JSON, or without the keys a report needs).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from toolbox.report.html import write_report

REQUIRED = ("schema", "scenario", "sizes", "action_ids", "objective", "methods")
"""Top-level keys every results.json written by ``toolbox.run`` has."""


def _results(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{path}: not found (run `python -m toolbox.run SCENARIO.yaml` first)") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror or exc})") from None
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m toolbox.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", type=Path, help="output folder of a run (holds results.json)")
    args = parser.parse_args(argv)
    path = args.directory / "results.json"
    try:
        results = _results(path)
        page = write_report(args.directory, results)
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
