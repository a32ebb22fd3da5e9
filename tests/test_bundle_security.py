"""Loading a saved model bundle from a stranger builds data only: every hostile bundle is one
BundleError naming the file, runs nothing (the marker file its payload would write stays
absent) and stays within bounded memory; every method kind the toolbox writes still loads."""

import json
import re
import subprocess
import sys
import tracemalloc

import pytest

import toolbox
from tests import bundle_cases as cases
from toolbox.bundle.read import BundleError
from toolbox.bundle.types import ALLOWED, LEGACY
from toolbox.model import _check_files


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return cases.write_runs(tmp_path_factory.mktemp("kinds"))


@pytest.fixture(scope="module")
def model(runs):
    return runs[0][1]


def test_the_allow_list_is_exactly_what_the_bundles_of_every_method_kind_hold(runs):
    seen = set()
    for _, folder in runs:
        for path in folder.glob("*.skops"):
            seen |= cases.skops_pairs(path.read_bytes())
    assert seen == ALLOWED - LEGACY  # the legacy pairs: committed bundles, tested there


def _assert_every_method_lists_what_the_run_listed(results, folder):
    ids = results["action_ids"]
    for name in results["model"]["methods"]:
        planner = toolbox.load(folder, name)
        if planner.method["kind"] == "random_order":  # draws anew at every call
            continue
        expected = [[ids[j] for j in row] for row in results["methods"][name]["test_lists"][:3]]
        assert [planner.select(planner.environment("test", i)) for i in range(3)] == expected, name


def test_every_method_kind_loads_and_lists_what_the_run_listed(runs):
    for results, folder in runs:
        _assert_every_method_lists_what_the_run_listed(results, folder)


def test_every_method_kind_shipped_without_its_skops_file_refits_to_the_run_lists(runs, tmp_path):
    for results, folder in runs:
        bundle = tmp_path / folder.parent.name
        cases.copy_refit(folder, bundle, results["model"]["methods"][0])
        _assert_every_method_lists_what_the_run_listed(results, bundle)
        assert not list(bundle.glob("*.skops"))


@pytest.mark.parametrize("case", sorted(cases.REFIT_CASES))
def test_hostile_refit_data_is_refused_in_one_line_and_runs_nothing(model, tmp_path, case):
    build, message = cases.REFIT_CASES[case]
    path, entry = cases.copy_refit(model, tmp_path / "bundle", "static_greedy")
    marker = tmp_path / "marker"
    build(path, entry, marker)
    with pytest.raises(BundleError, match=re.escape(f"{path}: ") + ".*" + re.escape(message)) as raised:
        toolbox.load(path.parent, "static_greedy")
    assert "\n" not in str(raised.value)
    assert not marker.exists()


@pytest.mark.parametrize("case", sorted(cases.SKOPS_CASES))
def test_a_hostile_skops_file_is_refused_and_runs_nothing(model, tmp_path, case):
    build, message = cases.SKOPS_CASES[case]
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    marker = tmp_path / "marker"
    build(path, marker)
    with pytest.raises(BundleError, match=re.escape(f"{path}: ") + ".*" + re.escape(message)):
        toolbox.load(path.parent, "static_greedy")
    assert not marker.exists()


@pytest.mark.parametrize("case", sorted(cases.TREE_CASES))
def test_a_tree_that_would_read_outside_memory_or_loop_is_refused(model, tmp_path, case):
    method, build, message = cases.TREE_CASES[case]
    path, _ = cases.copy_method(model, tmp_path / "bundle", method)
    build(path, tmp_path / "marker")
    with pytest.raises(BundleError, match=re.escape(f"{path}: ") + ".*" + re.escape(message)):
        toolbox.load(path.parent, method)


@pytest.mark.parametrize("case", sorted(cases.MANIFEST_CASES))
def test_a_manifest_field_of_the_wrong_type_is_one_error_naming_it(model, tmp_path, case):
    edit, message = cases.MANIFEST_CASES[case]
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    cases.edit_manifest(path.parent, edit)
    with pytest.raises(BundleError, match=re.escape(f"{path.parent / 'manifest.json'}: {message}")):
        toolbox.load(path.parent, "static_greedy")


@pytest.mark.parametrize("case", ["schema_bomb", "schema_bomb_lying_header"])
def test_a_zip_bomb_is_refused_in_bounded_memory(model, tmp_path, case):
    build, message = cases.SKOPS_CASES[case]
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    build(path, tmp_path / "marker")
    assert path.stat().st_size < 2 * cases.MiB  # unpacks to 1100 MiB
    tracemalloc.start()
    try:
        with pytest.raises(BundleError, match=re.escape(message)):
            toolbox.load(path.parent, "static_greedy")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 16 * cases.MiB


def test_a_huge_manifest_is_refused_without_reading_it(model, tmp_path):
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    with open(path.parent / "manifest.json", "r+b") as manifest:
        manifest.truncate(300 * cases.MiB)  # sparse: no disk used
    tracemalloc.start()
    try:
        with pytest.raises(BundleError, match=re.escape(
                f"{path.parent / 'manifest.json'}: is 314572800 bytes, more than the 4194304 a bundle's "
                "manifest may have")):
            toolbox.load(path.parent, "static_greedy")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < cases.MiB


def test_the_manifest_must_be_a_regular_file_inside_the_bundle(model, tmp_path):
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    (path.parent / "manifest.json").rename(tmp_path / "elsewhere.json")
    (path.parent / "manifest.json").symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(BundleError, match=re.escape(f"{path.parent / 'manifest.json'}: is a symbolic link")):
        toolbox.load(path.parent, "static_greedy")
    (path.parent / "manifest.json").unlink()
    (path.parent / "manifest.json").mkdir()
    with pytest.raises(BundleError, match=re.escape(f"{path.parent / 'manifest.json'}: is a directory, "
                                                    "not a regular file")):
        toolbox.load(path.parent, "static_greedy")


def test_a_data_file_must_be_a_regular_file_inside_the_bundle(model, tmp_path):
    folder = tmp_path / "bundle"
    cases.copy_method(model, folder, "static_greedy")
    (tmp_path / "library.json").write_text("{}")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["files"]["data_library.json"] = cases.sha256(tmp_path / "library.json")
    (folder / "data_library.json").symlink_to(tmp_path / "library.json")
    with pytest.raises(BundleError, match=re.escape(f"{folder / 'data_library.json'}: is a symbolic link")):
        _check_files(folder, manifest, ["data_library.json"])
    (folder / "data_library.json").unlink()
    (folder / "data_library.json").write_text("{}")
    _check_files(folder, manifest, ["data_library.json"])
    with pytest.raises(BundleError, match=re.escape("which is not a plain file name inside the bundle")):
        _check_files(folder, {"files": {"../library.json": manifest["files"]["data_library.json"]}},
                     ["../library.json"])


def test_refusals_are_bundle_errors_which_are_value_errors():
    assert toolbox.BundleError is BundleError and issubclass(BundleError, ValueError)


@pytest.mark.parametrize("case", ["reduce_check_output", "random_bytes"])
def test_the_plan_command_refuses_a_hostile_bundle_in_one_line(model, tmp_path, case):
    build, message = cases.SKOPS_CASES[case]
    path, _ = cases.copy_method(model, tmp_path / "bundle", "static_greedy")
    marker = tmp_path / "marker"
    build(path, marker)
    done = subprocess.run([sys.executable, "-m", "toolbox.plan", str(path.parent), "--select-only",
                           "--method", "static_greedy"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and done.stderr.startswith(f"{path}: ") and message in done.stderr
    assert not marker.exists()
