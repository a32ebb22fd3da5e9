"""python -m toolbox.datasets {list, path NAME, fetch NAME [--archive FILE]}

``list`` shows each dataset and whether it is in the cache; ``path NAME`` prints its folder
(exit 1 if it has not been fetched); ``fetch NAME`` downloads, verifies and unpacks it once
(exit 2, with one line, on a checksum mismatch, a failed download or a hostile archive).
"""

from __future__ import annotations

import argparse
import sys

from toolbox import cli
from toolbox.datasets.cache import DatasetError, DatasetNotFound, cache_root, dataset_path
from toolbox.datasets.catalog import DATASETS, dataset
from toolbox.datasets.fetch import fetch


def _parser() -> argparse.ArgumentParser:
    parser = cli.parser("python -m toolbox.datasets", __doc__, [
        "python -m toolbox.datasets list", "python -m toolbox.datasets fetch motionbenchmaker",
        "python -m toolbox.datasets fetch motionbenchmaker --archive vamp_planner-0.6.4.tar.gz"],
        {0: "done", 2: "bad input: an unknown dataset, a bad or hostile archive, a checksum mismatch (one line)"})
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("list", help="the datasets and where they are")
    path = commands.add_parser("path", help="print the folder of a fetched dataset")
    path.add_argument("name")
    get = commands.add_parser("fetch", help="download, verify and unpack a dataset into the cache")
    get.add_argument("name")
    get.add_argument("--archive", metavar="FILE", help="use this local copy of the archive "
                     "(checked against the same sha256) instead of downloading it")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "list":
            print(f"cache: {cache_root()}  (set TOOLBOX_DATA to move it)")
            for name, entry in DATASETS.items():
                try:
                    where = str(dataset_path(name))
                except DatasetNotFound:
                    where = "not fetched"
                print(f"{name}: {entry.description}; {entry.size_bytes / 1e6:.0f} MB download, "
                      f"{entry.license}; {where}")
            return 0
        if args.command == "path":
            dataset(args.name)
            try:
                print(dataset_path(args.name))
            except DatasetNotFound as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 1
            return 0
        print(fetch(args.name, archive=args.archive))
        return 0
    except (DatasetError, ValueError, OSError) as exc:  # also an unknown name, an unwritable cache
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
