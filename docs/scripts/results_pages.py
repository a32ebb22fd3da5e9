"""Write docs/results/NAME.md for every committed study ``reports/NAME/results.json``.

``python docs/scripts/results_pages.py`` rewrites the pages from the runs' own results
(:func:`toolbox.report.markdown.study_page`), with the paper's claims of the study's scenario
where its results predate them, as ``python -m toolbox.report DIR --scenario FILE`` does;
``tests/test_readme.py`` checks that the committed pages are what this script writes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from toolbox.report.__main__ import claims_from  # the checkout's toolbox, after sys.path
from toolbox.report.markdown import study_page

ABLATION = (("mbm_panda_paper_seeds", None), ("mbm_panda_data_library", "mbm_panda_paper_seeds"),
            ("mbm_panda_data_library_chomp100", "mbm_panda_data_library"),
            ("mbm_panda_data_library_edges", "mbm_panda_data_library_chomp100"),
            ("mbm_panda_both_libraries", "mbm_panda_data_library_edges"),
            ("mbm_panda", "mbm_panda_data_library_edges"))
"""The MotionBenchMaker Panda runs as one ablation: each study and the run it changes."""
ABLATION_PAGE = ROOT / "docs" / "results" / "mbm_panda_ablation.md"
DATASETS = ("motionbenchmaker",)
"""Datasets a study may need fetched first (named in its scenario's settings)."""


def studies() -> list[Path]:
    """Every committed study: a folder of reports/ with a results.json."""
    return sorted(p.parent for p in (ROOT / "reports").glob("*/results.json"))


def _has_claims(scenario: Path) -> bool:
    from toolbox.scenario.loading import load_scenario

    return load_scenario(scenario).report.paper is not None


def page(folder: Path) -> str:
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    scenario = Path("scenarios") / f"{folder.name}.yaml"
    recorded = ((results["scenario"].get("settings") or {}).get("report") or {}).get("paper")
    if (ROOT / scenario).is_file() and not recorded and _has_claims(ROOT / scenario):
        # results that predate the paper's claims take them from the run's own scenario
        results, _ = claims_from(ROOT / scenario, results, folder / "results.json")
    settings = json.dumps(results["scenario"].get("settings") or {})
    needs = next((d for d in DATASETS if d in settings), None)
    return study_page(results, folder.name, scenario.as_posix() if (ROOT / scenario).is_file() else None, needs)


def ablation() -> str:
    """The page of :data:`ABLATION`, the settings' defaults taken from today's models."""
    from toolbox.manipulation.config import ManipulationConfig
    from toolbox.report.ablation import ablation_page, flat

    runs = [(name, parent, json.loads((ROOT / "reports" / name / "results.json").read_text(encoding="utf-8")))
            for name, parent in ABLATION]
    defaults = flat({"domain": ManipulationConfig().model_dump(mode="json")})
    return ablation_page("MotionBenchMaker Panda: what each setting bought", runs, defaults)


def pages() -> dict[Path, str]:
    """``{docs/results/NAME.md: text}`` for every study, and the ablation page."""
    out = {ROOT / "docs" / "results" / f"{folder.name}.md": page(folder) for folder in studies()}
    out[ABLATION_PAGE] = ablation()
    return out


if __name__ == "__main__":
    for path, text in pages().items():
        path.write_text(text, encoding="utf-8")
        print(path.relative_to(ROOT))
