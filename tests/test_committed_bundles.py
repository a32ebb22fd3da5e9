"""Every committed reference report's saved model stays loadable by this toolbox: the
evaluation key that its scenario gives today is the one the run wrote into the bundle (a new
scenario field must not change it: see ``toolbox.manipulation.config_key.NEUTRAL_VALUES``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolbox.datasets import DatasetNotFound
from toolbox.evaluation import build_domain, evaluation_key
from toolbox.model import Planner, _manifest

REPORTS = Path(__file__).resolve().parents[1] / "reports"
COMMITTED = ("manipulation_paper", "mbm_panda", "mbm_panda_data_library", "mbm_panda_data_library_chomp100",
             "mbm_panda_data_library_edges", "mbm_panda_both_libraries",
             "mbm_panda_data_library_approach",
             "mbm_panda_family_holdout", "navigation_paper", "navigation_paper_dagger",
             "navigation_paper_world_textons", "navigation_regimes")


@pytest.mark.parametrize("name", COMMITTED)
def test_a_committed_bundle_has_the_key_its_scenario_gives_today(name):
    folder = REPORTS / name / "model"
    manifest = _manifest(folder)
    scenario = Planner(folder, manifest, {}, None).scenario  # as a loaded bundle reads it
    try:
        domain = build_domain(scenario)
    except (DatasetNotFound, ValueError) as error:
        if "fetch" not in str(error):
            raise
        pytest.skip(f"needs a dataset: {error}")
    assert evaluation_key(scenario, domain) == manifest["evaluation_key"]
    assert list(domain.action_ids()) == manifest["action_ids"]
