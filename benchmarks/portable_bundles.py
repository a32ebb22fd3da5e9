"""A run's bundle as shipped and as another installation loads it (refitted from its arrays).

For every method of ``RUN_DIR/model`` it prints the size of its ``.skops`` file (or that the
bundle left it out), the load time as shipped (the ``.skops`` file on this installation's
versions, else a refit) and the load time of a refit (as on another scikit-learn version:
the versions this process reports are changed so that every method refits), and whether the
first ``--environments`` test lists of each equal those the run reported (``random order``
draws anew at every call, so its lists differ by design). Then the bundle's files and total.

    python -m toolbox.run scenarios/quickstart_manipulation.yaml --out /tmp/qs
    python benchmarks/portable_bundles.py /tmp/qs
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a folder python -m toolbox.run wrote")
    parser.add_argument("--environments", type=int, default=3, help="test lists compared per method")
    args = parser.parse_args()
    import toolbox
    import toolbox.model as bundle_model

    folder = args.run_dir / "model"
    results = json.loads((args.run_dir / "results.json").read_text())
    manifest = json.loads((folder / "manifest.json").read_text())
    ids, installed = results["action_ids"], bundle_model.versions
    print(f"default method: {manifest.get('default_method')!r}")
    for entry in manifest["methods"]:
        name, row = entry["name"], []
        shipped = folder / entry["file"]
        row.append(f"{shipped.stat().st_size / 1e6:6.2f} MB skops" if entry["file"] in manifest["files"]
                   else "  refit only  ")
        for mode in ("as shipped", "refit"):
            bundle_model.versions = installed if mode == "as shipped" else (
                lambda: {**installed(), "scikit-learn": "0+another"})
            t0 = time.perf_counter()
            try:
                planner = toolbox.load(folder, name)
            except toolbox.BundleError as error:
                row.append(f"{mode}: refused ({str(error)[-60:]})")
                continue
            seconds = time.perf_counter() - t0
            expected = [[ids[j] for j in r] for r in results["methods"][name]["test_lists"][:args.environments]]
            got = [planner.select(planner.environment("test", i)) for i in range(len(expected))]
            row.append(f"{mode} {seconds:6.2f} s, lists equal: {got == expected}")
        bundle_model.versions = installed
        print(f"{name:42s} " + " | ".join(row), flush=True)
    sizes = {f.name: f.stat().st_size for f in folder.iterdir()}
    print("files:", ", ".join(f"{n} {s / 1e6:.2f} MB" for n, s in sorted(sizes.items())))
    print(f"bundle: {sum(sizes.values()) / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
