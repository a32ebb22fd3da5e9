"""Every committed reference report's saved model stays loadable by this toolbox: the
environments key that its scenario gives today is the one the run wrote into the bundle (a new
scenario field must not change it: see ``toolbox.manipulation.config_key.NEUTRAL_VALUES``),
and each of its model files passes the checks of a bundle from a stranger (manifest fields,
checksum, zip structure, every schema node on the allow-list). The versions a bundle must
match are checked apart: on another scikit-learn a method with refit data loads (refitted, its
lists verified), and one without is refused with a message saying why (the bundle predates
portable bundles, or the method's arrays did not fit the bundle's size bound) and how to get
it; on the same versions every method loads."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import toolbox

from toolbox.datasets import DatasetNotFound
from toolbox.evaluation import build_domain, environments_key
from toolbox.bundle.types import ALLOWED, KIND_CLASSES
from toolbox.model import STRICT_VERSIONS, Planner, _checked_file, _estimator, _manifest, versions

REPORTS = Path(__file__).resolve().parents[1] / "reports"
COMMITTED = ("manipulation_paper", "mbm_panda", "mbm_panda_paper_seeds", "mbm_panda_data_library",
             "mbm_panda_data_library_chomp100", "mbm_panda_data_library_edges", "mbm_panda_both_libraries", "mbm_ur5",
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
    assert environments_key(scenario, domain) == manifest["evaluation_key"]
    assert list(domain.action_ids()) == manifest["action_ids"]


@pytest.mark.parametrize("name", COMMITTED)
def test_every_model_file_of_a_committed_bundle_passes_the_allow_list(name):
    folder = REPORTS / name / "model"
    manifest = _manifest(folder)
    present = [m for m in manifest["methods"] if (folder / m["file"]).is_file()]
    assert present, "a committed bundle carries at least one model file"
    allowed = {qualified for _, qualified in ALLOWED}
    same_versions = all(versions()[k] == manifest["versions"][k] for k in STRICT_VERSIONS)
    for method in present:
        digest = manifest["files"][method["file"]]
        _, trusted = _checked_file(folder, method, digest)
        assert set(trusted) <= allowed and trusted, method["file"]
        if same_versions:  # built as toolbox.load builds it, its trees checked
            built = type(_estimator(folder, method, digest))
            assert f"{built.__module__}.{built.__qualname__}" in KIND_CLASSES[method["kind"]]


@pytest.mark.parametrize("name", COMMITTED)
def test_a_committed_bundle_loads_on_its_versions_and_says_how_to_rewrite_it_on_others(name):
    folder = REPORTS / name / "model"
    manifest = _manifest(folder)
    differ = [k for k in STRICT_VERSIONS if versions()[k] != manifest["versions"][k]]
    present = [m["name"] for m in manifest["methods"] if (folder / m["file"]).is_file()]
    if not differ:
        assert toolbox.load(folder, present[0]).name == present[0]
        return
    refits = [m["name"] for m in manifest["methods"] if m.get("refit")]
    if refits:  # a method with refit data refits on other versions and verifies its lists
        assert toolbox.load(folder, refits[0]).name == refits[0]
    stuck = [name for name in present if name not in refits]
    if not stuck:
        return
    written = ", ".join(f"{k} {manifest['versions'][k]} (this installation: {versions()[k]})" for k in differ)
    why = (f"holds no refit data for {stuck[0]!r} (its arrays did not fit the bundle's size bound); retrain "
           "with python -m toolbox.run on this installation" if manifest["schema"] >= 2 else
           "predates portable bundles (it holds no refit data); rewrite it on this installation with "
           "python -m toolbox.run SCENARIO.yaml --out DIR")
    with pytest.raises(toolbox.BundleError, match=re.escape(f"{folder}: the bundle was written with {written} and {why}")):
        toolbox.load(folder, stuck[0])
