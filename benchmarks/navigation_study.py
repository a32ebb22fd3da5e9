"""The whole 580-run rover study against its 10-minute target (issue 5), stage by stage.

    python benchmarks/navigation_study.py                  # fresh run in a temporary folder
    python benchmarks/navigation_study.py --out /tmp/np    # keep the output (and its store)
    python benchmarks/navigation_study.py --out /tmp/np --reuse   # reuse stored evaluations

Runs ``python -m toolbox.run scenarios/navigation_paper.yaml --fresh`` as a user would (a
subprocess with the scenario's 2 workers) and prints the wall time of each stage from its
``run.log`` and ``results.json``: evaluation, fitting (per method), the closed loop and the
report, and the total against the 10-minute target.

Then, on the study's stored data, the per-state prediction cost of the fast paths against the
plain ones they replaced (the named baselines, timed in this same run):

* ConSeqOpt regression and SCP at N = 30 and N = 5: linear slot scores applied block by block,
  the F part of every slot at once, and only the first N slots, against scoring the
  concatenated rows of every slot;
* one slot of the paper's slack-rescaling SVM: lazily scaled updates against the plain form.
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "navigation_paper.yaml"
TARGET_S = 600.0


def run_study(out_dir: Path, reuse: bool) -> tuple[float, float]:
    command = [sys.executable, "-m", "toolbox.run", str(SCENARIO), "--out", str(out_dir)]
    if not reuse:
        command.append("--fresh")
    print("$", " ".join(command), flush=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    wall_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the run and its worker processes
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall_s, cpu_s


def log_times(out_dir: Path) -> dict[str, float]:
    """Seconds since the run started at which each logged stage ended."""
    stamps = {}
    first = None
    for line in (out_dir / "run.log").read_text().splitlines():
        match = re.match(r"(\S+ \S+) INFO toolbox: (.*)", line)
        if not match:
            continue
        when = datetime.strptime(match.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()
        if match.group(2).startswith("scenario "):
            first, stamps = when, {}  # the log appends: keep the last run only
        stamps[match.group(2)] = when - first
    return stamps


def print_stages(out_dir: Path, wall_s: float, cpu_s: float) -> None:
    results = json.loads((out_dir / "results.json").read_text())
    stamps = log_times(out_dir)

    def at(prefix: str) -> float:
        return max((t for msg, t in stamps.items() if msg.startswith(prefix)), default=float("nan"))

    evaluation = results["evaluation"]
    fits = {name: m["fit_s"] for name, m in results["methods"].items() if m["kind"] != "oracle"}
    evaluated = at("evaluation: ")
    fitted = at("fitted ")
    closed = at("closed loop: ")
    report = at("report written")
    print(f"\nstudy: {results['sizes']['train']} training states, "
          f"{len(next(iter(results['closed_loop'].values()))['runs'])} closed-loop runs, budgets "
          f"{sorted(int(n) for n in results['closed_loop'])}, {len(fits)} fitted methods")
    print(f"  evaluation       {evaluation['wall_s']:6.1f} s  ({evaluation['evaluated']} evaluated, "
          f"{evaluation['reused']} reused); done at {evaluated:6.1f} s")
    print(f"  loading, fitting {fitted - evaluated:6.1f} s  (main process; the workers drive the "
          f"closed loop meanwhile); done at {fitted:6.1f} s")
    for name, seconds in fits.items():
        print(f"    {name:<34} {seconds:6.1f} s")
    print(f"  closed loop      {results['closed_loop_wall_s']:6.1f} s  (from the first fit to the "
          f"last run); done at {closed:6.1f} s")
    print(f"  report           {report - closed:6.1f} s  (metrics, pictures, recording, HTML); "
          f"done at {report:6.1f} s")
    print(f"  CPU time         {cpu_s:6.1f} s  (the run and its workers): {cpu_s / 2:.1f} s = "
          f"{cpu_s / 120:.2f} min of 2 cores; the cores were busy with it {cpu_s / 2 / wall_s:.0%} "
          "of the wall time (the rest: its serial parts, or other load on a shared machine)")
    verdict = "meets" if wall_s <= TARGET_S else "MISSES"
    print(f"  total wall       {wall_s:6.1f} s = {wall_s / 60:.2f} min (the subprocess): {verdict} "
          f"the {TARGET_S / 60:.0f}-minute target")


def _per_call_ms(function, repeats: int) -> float:
    function()
    start = time.perf_counter()
    for _ in range(repeats):
        function()
    return 1e3 * (time.perf_counter() - start) / repeats


def print_baselines(out_dir: Path, n_train: int) -> None:
    from toolbox import conseqopt as co
    from toolbox.dataset import dataset_from_records
    from toolbox.evaluation import build_domain, evaluation_key
    from toolbox.methods import build_method
    from toolbox.conseqopt.cost_sensitive import plain_slack_svm_iterates
    from toolbox.scenario import load_scenario
    from toolbox.store import Store

    scenario = load_scenario(SCENARIO)
    domain = build_domain(scenario)
    key = evaluation_key(scenario, domain)
    ids = tuple(domain.action_ids())
    with Store(out_dir / "store.sqlite") as store:
        train = dataset_from_records("train", [store.get(key, "train", i) for i in range(n_train)],
                                     ids, len(ids))
        test = dataset_from_records("test", [store.get(key, "test", i) for i in range(50)], ids, len(ids))
    print(f"\nprediction per state (fitted on {n_train} training states; 50 test states):")
    print(f"  {'method':<24}{'N':>4}{'fast ms':>10}{'plain ms':>10}{'speed-up':>10}")
    specs = {s.display_name: (i, s) for i, s in enumerate(scenario.methods)}
    for name in ("ConSeqOpt regression", "SCP"):
        index, spec = specs[name]
        method = build_method(spec, index, scenario, train).fit(train)
        fast = method.estimator
        plain = build_method(spec, index, scenario, train).fit(train).estimator
        # the plain path: the same compiled linear predictors, called on concatenated rows
        if isinstance(plain, co.SCP):
            linear = plain.predictor_
            plain.predictor_ = lambda Z, p=linear: p(Z)
        else:
            plain.predictors_ = [lambda Z, p=p: p(Z) for p in plain.predictors_]
        states = [test.F[i:i + 1] for i in range(test.n)]
        for n_slots in (30, 5):
            assert all(np.array_equal(fast.predict(F, n_slots=n_slots), plain.predict(F)[:, :n_slots])
                       for F in states[:10])
            fast_ms = np.mean([_per_call_ms(lambda F=F: fast.predict(F, n_slots=n_slots), 3)
                               for F in states])
            plain_ms = np.mean([_per_call_ms(lambda F=F: plain.predict(F), 3) for F in states])
            print(f"  {name:<24}{n_slots:>4}{fast_ms:>10.2f}{plain_ms:>10.2f}{plain_ms / fast_ms:>9.1f}x")
    objective = co.BestCost().prepare(train.library_cost())
    losses = objective.loss_matrix(train.library_cost(), np.empty((train.n, 0), dtype=np.intp))
    svm = co.OnlineSlackRescalingSVM(alpha=1e-3, n_epochs=5, random_state=0)
    start = time.perf_counter()
    svm.fit(train.X, losses)
    lazy_s = time.perf_counter() - start
    start = time.perf_counter()
    coef, _ = plain_slack_svm_iterates(train.X, losses, 1e-3, 5, 0.5, 0)
    plain_s = time.perf_counter() - start
    print(f"\nslack-rescaling SVM, one slot ({train.n} states x {losses.shape[1]} classes, 5 epochs): "
          f"lazy updates {lazy_s:.2f} s, plain form {plain_s:.2f} s ({plain_s / lazy_s:.1f}x); "
          f"largest weight difference {np.abs(svm.coef_ - coef).max():.1e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, help="output folder (default: a temporary one)")
    parser.add_argument("--reuse", action="store_true", help="reuse the store in --out")
    parser.add_argument("--baseline-train", type=int, default=600,
                        help="training states for the prediction baselines (default 600)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = args.out or Path(tmp) / "navigation_paper"
        wall_s, cpu_s = run_study(out_dir, args.reuse)
        print_stages(out_dir, wall_s, cpu_s)
        print_baselines(out_dir, args.baseline_train)


if __name__ == "__main__":
    main()
