"""``python -m toolbox.report DIR``: regenerate DIR/index.html from DIR/results.json."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from toolbox.report.html import write_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m toolbox.report", description=__doc__)
    parser.add_argument("directory", type=Path, help="output folder of a run (holds results.json)")
    args = parser.parse_args(argv)
    results_path = args.directory / "results.json"
    try:
        results = json.loads(results_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        print(f"{results_path}: not found (run `python -m toolbox.run SCENARIO.yaml` first)",
              file=sys.stderr)
        return 2
    except json.JSONDecodeError as exc:
        print(f"{results_path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}", file=sys.stderr)
        return 2
    if not isinstance(results, dict) or "methods" not in results or "scenario" not in results:
        print(f"{results_path}:1:1: not a toolbox results file (no 'scenario'/'methods')",
              file=sys.stderr)
        return 2
    print(write_report(args.directory, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
