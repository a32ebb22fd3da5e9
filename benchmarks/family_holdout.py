"""Generalization to an unseen scene family, for every family in turn.

Runs a ``moveit_problems`` scenario (default ``scenarios/mbm_panda_family_holdout.yaml``) once
per held-out family: the other families train, the held-out one tests, everything else as the
scenario says (recordings off). Each run is an ordinary ``toolbox.run`` output folder
(``OUT/<family>/``, with its store, so an interrupted study resumes); then one table prints,
per held-out family, the failures of the oracle (best of the library), the best fixed list
(static greedy), each learned method and the references at slots 1, 3 and the last, and each
learned method's paired difference in failures against the fixed list with its CI. The table
is also written as ``OUT/summary.md`` and ``OUT/summary.json``.

    python benchmarks/family_holdout.py --out /tmp/holdouts            # all seven, ~1 h on 2 cores
    python benchmarks/family_holdout.py --families box cage --out /tmp/holdouts
    python benchmarks/family_holdout.py --out /tmp/holdouts --summarize    # the table again
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from toolbox.workload import worker_count  # noqa: E402


def holdout_scenario(scenario, family: str):
    """``scenario`` with ``family`` tested and every other family of its lists training."""
    from toolbox.scenario import Scenario

    data = scenario.model_dump(mode="json")
    scenes = data["domain"]["scenes"]
    families = list(dict.fromkeys([*scenes["train_families"], *scenes["test_families"]]))
    if family not in families:
        raise SystemExit(f"--families: {family!r} is not one of the scenario's {families}")
    scenes["train_families"] = [f for f in families if f != family]
    scenes["test_families"] = [family]
    tested = "_" + "_".join(scenario.domain.scenes.test_families)
    data["name"] = f"{scenario.name.removesuffix(tested)}_{family}"
    data["report"]["recordings"] = 0
    return Scenario.model_validate(data)


def _failures(results: dict, name: str, slots: list[int]) -> list[float]:
    method = results["methods"][name]["slots"]["failures"]["mean"]
    return [method[min(k, len(method)) - 1] for k in slots]


def summary(results_by_family: dict[str, dict]) -> tuple[str, dict]:
    """The table of the study (markdown) and its figures (JSON-able)."""
    rows, figures = [], {}
    for family, results in results_by_family.items():
        n_slots = len(results["methods"]["static greedy"]["slots"]["failures"]["mean"])
        slots = sorted({1, min(3, n_slots), n_slots})
        versus = results["versus_fixed_list"]["methods"]
        entry = {"test": results["sizes"]["test"], "slots": slots, "failures": {}, "paired": {}}
        for name, method in results["methods"].items():
            if "failures" in method.get("slots", {}):
                entry["failures"][name] = _failures(results, name, slots)
            if name in versus:
                f = versus[name]["failures"]
                entry["paired"][name] = [[f[key][k - 1] for key in ("mean", "low", "high")]
                                         for k in slots]
        figures[family] = entry
    names = list(next(iter(figures.values()))["failures"]) if figures else []
    slot_text = "/".join(f"k={k}" for k in next(iter(figures.values()))["slots"]) if figures else ""
    header = "| held out | test | " + " | ".join(names) + " |"
    rows.append(f"Failures at {slot_text} on the held-out family (paired difference against "
                "the fixed list, with its 95% CI, below each learned method)\n")
    rows.append(header)
    rows.append("|" + "---|" * (len(names) + 2))
    for family, entry in figures.items():
        cells = []
        for name in names:
            text = "/".join(f"{round(v)}" for v in entry["failures"][name])
            if name in entry["paired"]:
                text += "<br>" + ", ".join(f"{round(m):+d} [{round(lo):+d}, {round(hi):+d}]"
                                           for m, lo, hi in entry["paired"][name])
            cells.append(text)
        rows.append(f"| {family} | {entry['test']} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n", figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default="scenarios/mbm_panda_family_holdout.yaml")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--families", nargs="*", default=None,
                        help="held-out families (default: every family of the scenario)")
    parser.add_argument("--workers", type=worker_count, default=None)
    parser.add_argument("--summarize", action="store_true",
                        help="only write the table from the runs already in OUT")
    args = parser.parse_args()

    from toolbox.pipeline import run
    from toolbox.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as error:
        print(error, file=sys.stderr)
        return 2
    scenes = getattr(scenario.domain, "scenes", None)
    if getattr(scenes, "kind", None) != "moveit_problems":
        print(f"{args.scenario}: not a scenario of MoveIt problem families "
              "(domain.scenes: {kind: moveit_problems})", file=sys.stderr)
        return 2
    families = args.families or list(dict.fromkeys([*scenes.train_families, *scenes.test_families]))
    done = {}
    for family in families:
        variant = holdout_scenario(scenario, family)
        if not args.summarize:
            print(f"== {family} held out: {variant.train} training problems of "
                  f"{', '.join(variant.domain.scenes.train_families)}", flush=True)
        out = args.out / family
        if args.summarize:
            done[family] = json.loads((out / "results.json").read_text(encoding="utf-8"))
            continue
        try:
            done[family] = run(variant, out, workers=args.workers)
        except ScenarioError as error:  # e.g. more test problems asked for than the family has
            print(f"{family} held out: {error}", file=sys.stderr)
            return 2
    table, figures = summary(done)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(table, encoding="utf-8")
    (args.out / "summary.json").write_text(json.dumps(figures, indent=1), encoding="utf-8")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
