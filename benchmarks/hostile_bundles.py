"""How long ``toolbox.load`` takes to refuse each hostile bundle, and the memory it uses.

Runs the two tiny synthetic scenarios of ``tests/bundle_cases.py`` (a model of every method
kind, about 15 s), then builds every hostile case of that module from them (each in a fresh
folder) and prints, per case, the wall time of the refusal (best of ``--repeat``), the peak
of Python allocations during it (tracemalloc, a separate run) and the first words of the
message. The target: every refusal under 2 s, in memory bounded by the caps of
``toolbox.bundle.read`` whatever the file claims. For comparison it also loads the largest
committed model file the same way (checks and build, without the version check: the
committed reports were written by another scikit-learn).

    PYTHONPATH=. python benchmarks/hostile_bundles.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import toolbox  # noqa: E402
from tests import bundle_cases as cases  # noqa: E402
from toolbox.bundle.read import BundleError  # noqa: E402
from toolbox.model import _estimator, _manifest  # noqa: E402


def _measure(call, repeat: int) -> tuple[float, int, str]:
    """Best wall time of ``call`` over ``repeat`` runs, its tracemalloc peak and its outcome."""
    best, outcome = float("inf"), ""
    for _ in range(repeat):
        start = time.perf_counter()
        try:
            call()
            outcome = "loaded"
        except BundleError as exc:
            outcome = str(exc)
        best = min(best, time.perf_counter() - start)
    tracemalloc.start()
    try:
        try:
            call()
        except BundleError:
            pass
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return best, peak, outcome


def _cases(model: Path, scratch: Path):
    """(name, folder, method) of every hostile case, built in ``scratch``."""
    for name, (build, _) in sorted(cases.SKOPS_CASES.items()):
        path, _ = cases.copy_method(model, scratch / name / "bundle", "static_greedy")
        build(path, scratch / name / "marker")
        yield name, path.parent, "static_greedy"
    for name, (method, build, _) in sorted(cases.TREE_CASES.items()):
        path, _ = cases.copy_method(model, scratch / name / "bundle", method)
        build(path, scratch / name / "marker")
        yield name, path.parent, method
    for name, (edit, _) in sorted(cases.MANIFEST_CASES.items()):
        path, _ = cases.copy_method(model, scratch / f"manifest_{name}" / "bundle", "static_greedy")
        cases.edit_manifest(path.parent, edit)
        yield f"manifest_{name}", path.parent, "static_greedy"
    path, _ = cases.copy_method(model, scratch / "manifest_300MB" / "bundle", "static_greedy")
    with open(path.parent / "manifest.json", "r+b") as manifest:
        manifest.truncate(300 * cases.MiB)
    yield "manifest_300MB", path.parent, "static_greedy"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        model = cases.write_runs(scratch)[0][1]
        rows = []
        for name, folder, method in _cases(model, scratch / "cases"):
            seconds, peak, outcome = _measure(lambda: toolbox.load(folder, method), args.repeat)
            marker = folder.parent / "marker"
            rows.append((name, seconds, peak, outcome, marker.exists()))
        reports = Path(__file__).resolve().parents[1] / "reports"
        largest = max(reports.glob("*/model/*.skops"), key=lambda p: p.stat().st_size)
        entry = next(m for m in _manifest(largest.parent)["methods"] if m["file"] == largest.name)
        digest = _manifest(largest.parent)["files"][largest.name]
        seconds, peak, _ = _measure(lambda: _estimator(largest.parent, entry, digest), args.repeat)
        rows.append((f"valid: {largest.relative_to(reports)} ({largest.stat().st_size / 1e6:.1f} MB)",
                     seconds, peak, "built", False))
    width = max(len(r[0]) for r in rows)
    print(f"{'case':<{width}}  {'time':>8}  {'peak':>9}  outcome")
    for name, seconds, peak, outcome, ran in rows:
        words = outcome.split(": ", 1)[-1][:70]
        print(f"{name:<{width}}  {1e3 * seconds:>6.1f}ms  {peak / 2**20:>7.2f}MB  "
              f"{'MARKER WRITTEN ' if ran else ''}{words}")
    slowest = max(rows[:-1], key=lambda r: r[1])
    print(f"slowest refusal: {slowest[0]} {slowest[1]:.2f} s; largest peak: "
          f"{max(r[2] for r in rows[:-1]) / 2**20:.1f} MB; markers written: {sum(r[4] for r in rows)}")


if __name__ == "__main__":
    main()
