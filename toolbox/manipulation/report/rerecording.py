"""The meshcat recordings of a finished arm report made again with the current drawing code,
without its evaluation store: ``python -m toolbox.manipulation.report.rerecording REPORT_DIR ...``.

A report's ``results.json`` names its recordings (assets of kind ``recording``,
``recordings/test_NNN.html``, titled with why each was shown) and keeps every method's test
lists. For each recorded test scene, the scenario the run ran (``results.json``'s settings, its
files read from this checkout; or ``--scenario``) rebuilds the scene from its seed and evaluates
only the seeds the recording shows: the main method's list, the straight line and the fixed
list's. An evaluation is a function of the
scene and the seed, so the outcomes are the run's; each new caption is compared with the
one ``results.json`` stored (printed ``same`` or ``differs``). Only the recordings are
rewritten (same file names); ``results.json`` and the page are left as they are.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from toolbox.domain import ReportContext
from toolbox.manipulation.report.assets import fixed_list_name, record_test_episode
from toolbox.manipulation.seeds.library import STRAIGHT_LINE

_RECORDING = re.compile(r"recordings/test_(\d+)\.html$")


def recorded_scenes(results: Mapping) -> list[tuple[int, str, str]]:
    """``(test scene, why it was shown, stored caption)`` of every recording ``results`` names."""
    out = []
    for asset in results.get("assets") or []:
        match = _RECORDING.search(str(asset.get("path", ""))) if asset.get("kind") == "recording" else None
        if match is not None:
            title = str(asset.get("title", ""))
            why = title.split("): ", 1)[1] if "): " in title else ""
            out.append((int(match[1]), why, str(asset.get("caption", ""))))
    return out


def run_scenario(results: Mapping, checkout: Path):
    """The scenario a run ran, from its ``results.json`` settings, with the files it named in
    the checkout it ran from (``scenario.path`` names its file there) read from ``checkout``."""
    from toolbox.scenario import Scenario

    ran_from = Path(results["scenario"]["path"]).parent.parent
    text = json.dumps(results["scenario"]["settings"]).replace(
        json.dumps(f"{ran_from}/")[1:-1], json.dumps(f"{Path(checkout).resolve()}/")[1:-1])
    scenario = Scenario.model_validate_json(text, context={"base_dir": str(Path(checkout) / "scenarios"),
                                                           "check_files": True})
    scenario._source = Path(checkout) / "scenarios" / Path(results["scenario"]["path"]).name
    return scenario


def rerecord(report_dir: Path, scenario_path: Path | None = None,
             checkout: Path = Path(".")) -> list[tuple[int, bool]]:
    """Record again every test episode ``report_dir/results.json`` names; ``(scene, whether
    its caption is the stored one)`` for each."""
    from toolbox.evaluation import build_domain, environment_seed, environments_key, evaluation_key
    from toolbox.scenario.loading import load_scenario

    report_dir = Path(report_dir)
    results = json.loads((report_dir / "results.json").read_text(encoding="utf-8"))
    scenario = run_scenario(results, checkout) if scenario_path is None else load_scenario(scenario_path)
    domain = build_domain(scenario)
    key = evaluation_key(scenario, domain)
    stored = (results.get("evaluation") or {}).get("key")
    # a run from before the measures' version entered the key has today's environments key
    same = stored in (key, environments_key(scenario, domain))
    print(f"{report_dir}: {scenario_path or 'the scenario of results.json'}, evaluation key "
          f"{'as the run' if same else f'{key[:12]} (the run: {str(stored)[:12]})'}")
    ids = tuple(results["action_ids"])
    if list(ids) != list(domain.action_ids()) + list(domain.reference_ids()):
        raise ValueError(f"{scenario.source}: its actions are not the run's")
    learned = [m.display_name for m in scenario.methods if m.role == "learned"]
    lists = {name: np.asarray(m["test_lists"]) for name, m in results["methods"].items()}
    n_test = int(results["sizes"]["test"])
    outcomes = {"test": {"cost": np.full((n_test, len(ids)), np.nan), "success": np.zeros((n_test, len(ids)), bool)}}
    evaluated: dict[int, dict] = {}
    context = ReportContext(
        out_dir=report_dir, action_ids=ids, n_library=int(results["sizes"]["n_actions"]),
        outcomes=outcomes, lists=lists, main_method=learned[0] if learned else None, n_recordings=0,
        environment=lambda split, i: domain.environment(split, i, environment_seed(scenario.random_seed, split, i)),
        arrays=lambda split, i: evaluated[i])
    fixed = fixed_list_name(context, results)
    checked = []
    for i, why, caption in recorded_scenes(results):
        columns = [] if context.main_method is None else [int(j) for j in lists[context.main_method][i]]
        columns += [ids.index(STRAIGHT_LINE)] if STRAIGHT_LINE in ids else []
        columns += [] if fixed is None else [int(j) for j in lists[fixed][i]]
        columns = list(dict.fromkeys(columns))
        scene = context.environment("test", i)
        evaluations = domain.evaluate(scene, [ids[j] for j in columns])
        for j, e in zip(columns, evaluations):
            outcomes["test"]["cost"][i, j], outcomes["test"]["success"][i, j] = e.cost, e.success
        evaluated[i] = {ids[j]: dict(e.arrays) for j, e in zip(columns, evaluations)}
        asset = record_test_episode(domain, context, i, why, results)
        same = asset["caption"] == caption
        print(f"  {asset['path']}: {len(columns)} seeds evaluated, outcomes "
              f"{'same' if same else 'differ'} as results.json" + ("" if same else f"\n    now:    {asset['caption']}"
                                                                 f"\n    stored: {caption}"))
        checked.append((i, same))
    return checked


def main(argv: list[str] | None = None) -> int:
    from toolbox.cli import parser as command

    parser = command("python -m toolbox.manipulation.report.rerecording", __doc__,
                     ["python -m toolbox.manipulation.report.rerecording reports/mbm_panda reports/manipulation_paper"],
                     {0: "every recording made again shows the outcomes results.json stored",
                      1: "some recording shows other outcomes (its new and stored captions are printed)",
                      2: "bad input: a folder without results.json, a scenario that is not the run's"})
    parser.add_argument("reports", nargs="+", type=Path, help="report folders, e.g. reports/mbm_panda")
    parser.add_argument("--scenario", type=Path, default=None,
                        help="the scenario file (default: the one results.json ran; one report only)")
    args = parser.parse_args(argv)
    if args.scenario is not None and len(args.reports) > 1:
        parser.error("--scenario names the scenario of one report")
    differ = 0
    try:
        for report in args.reports:
            differ += sum(not same for _, same in rerecord(report, args.scenario))
    except (ValueError, OSError, KeyError) as exc:  # a bad folder, results.json or scenario
        print(" ".join(str(exc).split()), file=sys.stderr)
        return 2
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
