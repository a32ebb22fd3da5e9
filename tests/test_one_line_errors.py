"""One line for every error: bad input is located in the scenario file (exit 2, nothing
written), an internal error is one line pointing to ``run.log`` (exit 1), and
``python -m toolbox.scenario check`` runs exactly the checks ``python -m toolbox.run`` makes
before it evaluates, with the same lines, sorted by position."""

from __future__ import annotations

import re
import sqlite3
import subprocess
import sys
from typing import Literal

import pytest

from toolbox import pipeline, registry, run
from toolbox.scenario import __main__ as scenario_command
from toolbox.scenario import ScenarioError, load_scenario
from toolbox.scenario.schema import ExistingFile, StrictModel
from toolbox.store import Store

SYNTHETIC = """\
name: tiny
random_seed: 3
train: 12
test: 6
slots: 2
domain: {kind: synthetic, n_actions: 8, n_groups: 2}
methods:
  - {kind: static_greedy}
  - {kind: reference, action: first_action}
evaluation: {workers: 1}
report: {recordings: 0, bootstrap_resamples: 100}
"""

ARM = """\
name: arm
random_seed: 1
train: 2
test: 2
slots: 2
domain:
  kind: manipulation
  fallback: {enabled: true}
methods:
  - {kind: static_greedy}
  - {kind: reference, action: straigt_line}
"""


def _write(tmp_path, text: str, name: str = "scenario.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _check_and_run(path, out, capsys) -> tuple[tuple[int, str, str], tuple[int, str, str]]:
    """(status, stdout, stderr) of ``scenario check`` and of ``run`` on one file, in process."""
    checked = scenario_command.main(["check", str(path)])
    check_out, check_err = capsys.readouterr()
    ran = run.main([str(path), "--out", str(out)])
    run_out, run_err = capsys.readouterr()
    return (checked, check_out, check_err), (ran, run_out, run_err)


# --- a misspelt key, a misspelt reference action ---------------------------------------------
def test_a_misspelt_required_key_is_one_line_the_unknown_key_with_its_did_you_mean(tmp_path, capsys):
    path = _write(tmp_path, SYNTHETIC.replace("slots: 2", "slot: 2"))
    expected = f"{path}:5:1: slot: unknown key (did you mean 'slots'?)\n"
    checked, ran = _check_and_run(path, tmp_path / "out", capsys)
    assert checked == ran == (2, "", expected)
    assert not (tmp_path / "out").exists()


def test_a_misspelt_key_in_a_domain_section_is_one_line(tmp_path):
    path = _write(tmp_path, SYNTHETIC.replace("n_groups: 2", "n_grups: 2"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == [f"{path}:6:41: domain.n_grups: unknown key (did you mean 'n_groups'?)"]


def test_a_missing_key_without_a_misspelling_is_still_reported(tmp_path):
    path = _write(tmp_path, SYNTHETIC.replace("slots: 2\n", "").replace("test: 6", "tset: 6"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == [
        f"{path}:1:1: slots: required key is missing",
        f"{path}:4:1: tset: unknown key (did you mean 'test'?)",
    ]


def test_check_runs_what_run_runs_a_misspelt_reference_action(tmp_path):
    path, out = _write(tmp_path, ARM), tmp_path / "out"
    expected = (f"{path}:11:31: methods.1.action: unknown reference action 'straigt_line' (did you "
                "mean 'straight_line'?); this domain has ['straight_line', 'rrt_connect']\n")
    for command in (["-m", "toolbox.scenario", "check", str(path)],
                    ["-m", "toolbox.run", str(path), "--out", str(out)]):
        done = subprocess.run([sys.executable, *command], capture_output=True, text=True, timeout=600)
        assert (done.returncode, done.stdout, done.stderr) == (2, "", expected), command
    assert not out.exists()


# --- every problem, sorted by position -------------------------------------------------------
def test_schema_problems_are_sorted_by_position(tmp_path):
    path = _write(tmp_path, """\
name: tiny
random_seed: 3
methods:
  - {kind: static_greedy, nmae: fixed}
train: yes
slot: 2
test: 6
domain: {kind: synthetic, n_actions: 0}
""")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == [
        f"{path}:4:27: methods.0.nmae: unknown key (did you mean 'name'?)",
        f"{path}:5:8: train: Input should be a valid integer; found True (YAML reads "
        "yes/no/on/off/true/false as booleans)",
        f"{path}:6:1: slot: unknown key (did you mean 'slots'?)",
        f"{path}:8:38: domain.n_actions: Input should be greater than or equal to 2; found 0",
    ]


def test_every_problem_the_domain_finds_is_listed_sorted_by_position(tmp_path, capsys):
    path = _write(tmp_path, """\
name: tiny
random_seed: 3
train: 12
test: 6
slots: 9
report: {fallback_action: firstaction}
domain: {kind: synthetic, n_actions: 8, n_groups: 2}
methods:
  - {kind: reference, action: first_actoin}
evaluation: {dagger_rounds: 1}
""")
    expected = [
        f"{path}:5:8: slots: must be <= the library size (8 actions); found 9",
        f"{path}:6:27: report.fallback_action: unknown reference action 'firstaction' (did you "
        "mean 'first_action'?); this domain has ['first_action']",
        f"{path}:9:31: methods.0.action: unknown reference action 'first_actoin' (did you mean "
        "'first_action'?); this domain has ['first_action']",
        f"{path}:10:29: evaluation.dagger_rounds: the synthetic domain cannot roll out a fitted "
        "method (it has no closed loop); use 0",
    ]
    with pytest.raises(ScenarioError) as info:
        pipeline.prepare(load_scenario(path))
    assert info.value.problems == expected
    checked, ran = _check_and_run(path, tmp_path / "out", capsys)
    assert checked == ran == (2, "", "\n".join(expected) + "\n")
    assert not (tmp_path / "out").exists()


def test_check_takes_several_files_and_reports_each(tmp_path, capsys):
    good = _write(tmp_path, SYNTHETIC, "good.yaml")
    bad = _write(tmp_path, SYNTHETIC.replace("action: first_action", "action: zzz"), "bad.yaml")
    assert scenario_command.main(["check", str(good), str(bad)]) == 2
    out, err = capsys.readouterr()
    assert out.startswith(f"# {good}\nname: tiny\n")
    assert out.count("# digest: ") == 1
    assert err == (f"{bad}:9:31: methods.1.action: unknown reference action 'zzz'; this "
                   "domain has ['first_action']\n")


# --- a schema-valid scenario whose domain cannot be built ------------------------------------
def _assert_one_located_line(path, out, capsys, expected_start: str, contains: str = "") -> None:
    checked, ran = _check_and_run(path, out, capsys)
    assert checked == ran
    status, stdout, stderr = ran
    assert (status, stdout) == (2, "")
    assert stderr.count("\n") == 1 and stderr.startswith(expected_start) and contains in stderr
    assert not out.exists()


def test_a_robot_file_drake_rejects_is_one_located_line(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent '
                    'link="a"/><child link="nowhere"/><axis xyz="0 0 1"/></joint></robot>')
    path = _write(tmp_path, ARM.replace("straigt_line", "straight_line").replace(
        "  fallback: {enabled: true}\n", "  robot: {model: arm.urdf, base_link: a, tool_frame: null}\n"))
    _assert_one_located_line(path, tmp_path / "out", capsys, f"{path}:8:18: domain.robot.model: {urdf}: ",
                             "Could not find link named 'nowhere'")


def test_a_seed_library_file_of_the_wrong_content_is_one_located_line(tmp_path, capsys):
    library = tmp_path / "seeds.json"
    library.write_text("[]")
    path = _write(tmp_path, ARM.replace("straigt_line", "straight_line").replace(
        "  fallback: {enabled: true}\n", "  seeds: {library_file: seeds.json}\n"))
    _assert_one_located_line(
        path, tmp_path / "out", capsys,
        f"{path}:8:25: domain.seeds.library_file: ", "not a 'toolbox seed library' file of version 1")


class BrittleConfig(StrictModel):
    """A domain whose construction fails the way a third-party library may fail."""

    kind: Literal["brittle_test"]
    table: ExistingFile
    failure: Literal["runtime_error_naming_the_file", "key_error", "none"] = "none"


class BrittleDomain:
    def __init__(self, config: BrittleConfig, random_seed: int):
        if config.failure == "runtime_error_naming_the_file":
            raise RuntimeError(f"{config.table}:1: error:\n  no table in\n  this file")
        if config.failure == "key_error":
            raise KeyError("frames")
        self.config = config

    def action_ids(self) -> list[str]:
        return ["a", "b", "c"]

    def reference_ids(self) -> list[str]:
        return []

    def evaluation_key(self) -> dict:
        raise OSError(5, "Input/output error", self.config.table)


@pytest.fixture
def brittle_domain():
    registry.register("brittle_test", config="tests.test_one_line_errors:BrittleConfig",
                      domain="tests.test_one_line_errors:BrittleDomain")
    yield
    registry.unregister("brittle_test")


BRITTLE = """\
name: brittle
random_seed: 1
train: 4
test: 4
slots: 2
domain:
  kind: brittle_test
  table: table.txt
  failure: {failure}
methods: [{{kind: static_greedy}}]
"""


@pytest.mark.parametrize("failure, expected", [
    ("runtime_error_naming_the_file", "8:10: domain.table: RuntimeError: {table}:1: error: no table in this file"),
    ("key_error", "7:3: domain: KeyError: 'frames'"),
    ("none", "8:10: domain.table: OSError: [Errno 5] Input/output error: '{table}'"),
])
def test_whatever_the_domain_raises_while_preparing_is_one_located_line(
        brittle_domain, tmp_path, capsys, failure, expected):
    table = tmp_path / "table.txt"
    table.write_text("legs: 4\n")
    path = _write(tmp_path, BRITTLE.format(failure=failure))
    line = f"{path}:{expected.format(table=table)}"
    with pytest.raises(ScenarioError, match=f"^{re.escape(line)}$"):
        pipeline.prepare(load_scenario(path))
    _assert_one_located_line(path, tmp_path / "out", capsys, line + "\n")


# --- an internal error: one line, the traceback in run.log -----------------------------------
FULL_DISK = """\
import errno, logging, sqlite3, sys
from toolbox import run, store

real_put, puts = store.Store.put, []


class FullDisk:
    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self):
        raise OSError(errno.ENOSPC, "No space left on device")

    def close(self):
        pass


def put(self, key, record):
    puts.append(record.index)
    if len(puts) > 3:
        if sys.argv[1] == "log-full-too":
            for handler in logging.getLogger("toolbox").handlers:
                if isinstance(handler, logging.FileHandler):
                    handler.stream = FullDisk()
        raise sqlite3.OperationalError("database or disk is full")
    real_put(self, key, record)


store.Store.put = put
sys.exit(run.main(sys.argv[2:]))
"""


@pytest.mark.parametrize("disk", ["store-full", "log-full-too"])
def test_an_internal_error_is_one_line_and_its_traceback_is_in_run_log(tmp_path, disk):
    driver, path, out = _write(tmp_path, FULL_DISK, "driver.py"), _write(tmp_path, SYNTHETIC), tmp_path / "out"
    done = subprocess.run([sys.executable, str(driver), disk, str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    where = (f"see {out / 'run.log'} for the traceback" if disk == "store-full"
             else f"its traceback could not be written to {out / 'run.log'}")
    assert done.returncode == 1  # stdout holds only the progress lines a pipe is shown
    assert all(": started (" in line or " env in " in line for line in done.stdout.splitlines()), done.stdout
    assert done.stderr == (f"internal error: OperationalError: database or disk is full ({where}; "
                           f"finished evaluations are kept in {out / 'store.sqlite'})\n")
    log = (out / "run.log").read_text()
    if disk == "store-full":
        assert "Traceback (most recent call last)" in log
        assert log.rstrip().endswith("sqlite3.OperationalError: database or disk is full")
    else:
        assert "Traceback" not in log
    with Store(out / "store.sqlite") as store:
        assert store.count() == 3  # the environments stored before the disk filled are kept
    assert not (out / "results.json").exists()


def test_an_error_the_store_raises_is_internal_not_bad_input(tmp_path, monkeypatch, capsys):
    def full(self, key, record):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(Store, "put", full)
    out = tmp_path / "out"
    assert run.main([str(_write(tmp_path, SYNTHETIC)), "--out", str(out), "-v"]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines[-1].startswith("internal error: OperationalError: database or disk is full (see ")
    assert not any("Traceback" in line or "internal error" in line for line in lines[:-1])
    assert "Traceback (most recent call last)" in (out / "run.log").read_text()
