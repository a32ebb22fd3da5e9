"""Scenario loading: every shipped file loads; every kind of bad input is a located ScenarioError."""

import random
import re
import subprocess
import sys
from pathlib import Path

import pydantic
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import SCENARIOS
from toolbox.scenario import ScenarioError, load_scenario

GOOD = """\
name: tiny
random_seed: 3
train: 20
test: 10
slots: 3
domain:
  kind: synthetic
  n_actions: 12
  n_groups: 4
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt}
  - kind: conseqopt_classifier
    estimator: {kind: slack_svm, n_epochs: 3}
  - {kind: static_greedy}
"""


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.name for p in SCENARIOS])
def test_every_shipped_scenario_loads(path):
    scenario = load_scenario(path)
    assert scenario.name == yaml.safe_load(path.read_text())["name"]
    assert scenario.source == path
    with pytest.raises(pydantic.ValidationError, match="Instance is frozen"):
        scenario.train = 1


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_good_scenario_and_digest(tmp_path):
    a = load_scenario(_write(tmp_path, GOOD))
    b = load_scenario(_write(tmp_path, GOOD.replace("n_epochs: 3", "n_epochs: 4"), "t.yaml"))
    assert a.methods[1].estimator.n_epochs == 3
    assert a.digest() != b.digest()
    assert a.digest() == load_scenario(_write(tmp_path, GOOD, "u.yaml")).digest()


CASES = [
    ("syntax", GOOD.replace("random_seed: 3", "random_seed: [3"), "YAML syntax error: expected ',' or ']'"),
    ("empty", "", "s.yaml:1:1: the scenario file is empty"),
    ("not-mapping", "- 1\n- 2\n", "s.yaml:1:1: the top level must be a mapping"),
    ("duplicate", GOOD.replace("test: 10", "test: 10\ntrain: 5"), "s.yaml:5:1: duplicate key 'train' (first defined at line 3)"),
    ("unknown-key", GOOD.replace("n_groups: 4", "n_grups: 4"), "s.yaml:9:3: domain.n_grups: unknown key (did you mean 'n_groups'?)"),
    ("unknown-nested-key", GOOD.replace("n_epochs: 3", "n_epoch: 3"), "s.yaml:13:34: methods.1.estimator.n_epoch: unknown key (did you mean 'n_epochs'?)"),
    ("yes-for-int", GOOD.replace("train: 20", "train: yes"), "s.yaml:3:8: train: Input should be a valid integer; found True (YAML reads"),
    ("ten-for-number", GOOD.replace("n_groups: 4", "n_groups: 4\n  penalty: ten"), "s.yaml:10:12: domain.penalty: Input should be a valid number; found 'ten'"),
    ("out-of-range", GOOD.replace("slots: 3", "slots: 0"), "s.yaml:5:8: slots: Input should be greater than or equal to 1; found 0"),
    ("unknown-domain", GOOD.replace("kind: synthetic", "kind: synthetik"), "s.yaml:7:9: domain.kind: unknown kind 'synthetik' (did you mean 'synthetic'?)"),
    ("unknown-method", GOOD.replace("kind: static_greedy", "kind: static_gredy"), "s.yaml:14:12: methods.2.kind: unknown kind 'static_gredy' (did you mean 'static_greedy'?)"),
    ("missing-key", GOOD.replace("test: 10\n", ""), "s.yaml:1:1: test: required key is missing"),
    ("duplicate-method-name", GOOD.replace("{kind: static_greedy}", "{kind: static_greedy, name: ConSeqOpt}"),
     "s.yaml:14:33: methods.2.name: duplicate method name 'ConSeqOpt' (also methods.0)"),
    ("bad-name", GOOD.replace("name: tiny", "name: 'my run!'"), "s.yaml:1:7: name: String should match pattern"),
    ("method-budget-not-run", GOOD.replace("{kind: static_greedy}", "{kind: static_greedy, closed_loop_slots: [2]}"),
     "s.yaml:14:47: methods.2.closed_loop_slots.0: must be one of the closed-loop budgets [3]; found 2"),
    ("validator-names-a-key", GOOD.replace("kind: synthetic\n  n_actions: 12\n  n_groups: 4",
                                            "kind: navigation\n  map: {kind: procedural, roads: {terrain: highway}}"),
     "s.yaml:8:44: domain.map.roads.terrain: unknown terrain class 'highway'; choose from ['road', "),
    ("exponent-float-not-finite", GOOD.replace("n_groups: 4", "n_groups: 4\n  penalty: 1e999"),
     "s.yaml:10:12: domain.penalty: must be finite; found inf"),
]


@pytest.mark.parametrize("text, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_scenarios_give_located_errors(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(str(path.parent) + "/")
    assert message in str(info.value), str(info.value)


@pytest.mark.parametrize("first", ["toolbox.scenario", "toolbox.scenario.loading", "toolbox.scenario.reference"])
def test_modules_import_in_any_order(first):
    """``toolbox.scenario.loading`` imports ``toolbox.scenario``, which re-exports its loader."""
    code = (f"import {first}\n"
            "from toolbox.scenario import ScenarioError, load_scenario, scenario_error, OracleMethod\n"
            "import toolbox.scenario.loading as loading, toolbox.scenario.methods as specs\n"
            "assert load_scenario is loading.load_scenario and scenario_error is loading.scenario_error\n"
            "assert loading.ScenarioError is ScenarioError and OracleMethod is specs.OracleMethod\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_problem_on_its_own_located_line(tmp_path):
    text = GOOD.replace("train: 20", "train: yes").replace("n_groups: 4", "n_grups: 4")
    path = _write(tmp_path, text.replace("n_epochs: 3", "n_epochs: -1"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == [
        f"{path}:3:8: train: Input should be a valid integer; found True (YAML reads yes/no/on/off/true/false as booleans)",
        f"{path}:9:3: domain.n_grups: unknown key (did you mean 'n_groups'?)",
        f"{path}:13:44: methods.1.estimator.n_epochs: Input should be greater than or equal to 1; found -1",
    ]
    assert str(info.value).startswith(info.value.problems[0] + "\n")


def test_check_command_prints_the_resolved_scenario_and_its_digest(tmp_path):
    good, bad = _write(tmp_path, GOOD), _write(tmp_path, GOOD.replace("slots: 3", "slots: 0"), "bad.yaml")
    done = subprocess.run([sys.executable, "-m", "toolbox.scenario", "check", str(good)],
                          capture_output=True, text=True, check=True)
    scenario = load_scenario(good)
    assert yaml.safe_load(done.stdout) == scenario.model_dump(mode="json")
    assert done.stdout.splitlines()[-1] == f"# digest: {scenario.digest()}"
    failed = subprocess.run([sys.executable, "-m", "toolbox.scenario", "check", str(bad)],
                            capture_output=True, text=True)
    assert (failed.returncode, failed.stdout) == (2, "")
    assert failed.stderr == f"{bad}:5:8: slots: Input should be greater than or equal to 1; found 0\n"


def test_scenario_help_is_short():
    done = subprocess.run([sys.executable, "-m", "toolbox.scenario", "--help"], capture_output=True,
                          text=True, check=True)
    assert len(done.stdout.splitlines()) <= 16
    assert "examples:" in done.stdout and "exit status:" in done.stdout
    assert "check FILE" in done.stdout and "reference [--readme README.md]" in done.stdout
    wrong = subprocess.run([sys.executable, "-m", "toolbox.scenario", "chekc", "x.yaml"],
                           capture_output=True, text=True)
    assert wrong.returncode == 2 and wrong.stderr.startswith("usage: python -m toolbox.scenario check FILE")


def test_missing_file():
    with pytest.raises(ScenarioError, match=re.escape("nope.yaml:1:1: scenario file not found")):
        load_scenario("nope.yaml")


def test_referenced_file_must_exist(tmp_path):
    from toolbox.scenario.schema import ExistingFile, StrictModel

    class WithFile(StrictModel):
        image: ExistingFile

    (tmp_path / "there.png").write_bytes(b"x")
    found = WithFile.model_validate_json('{"image": "there.png"}', context={"base_dir": str(tmp_path)})
    assert found.image == str((tmp_path / "there.png").resolve())
    with pytest.raises(pydantic.ValidationError, match="file not found"):
        WithFile.model_validate_json('{"image": "gone.png"}', context={"base_dir": str(tmp_path)})
    with pytest.raises(pydantic.ValidationError, match=re.escape(f"not a regular file: {tmp_path}")):
        WithFile.model_validate_json('{"image": "."}', context={"base_dir": str(tmp_path)})


# --- fuzz: mutate the real scenario files; only ScenarioError may escape ----------------------
def _mutations(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    choice = rng.randrange(7)
    i = rng.randrange(len(lines)) if lines else 0
    junk = rng.choice(["yes", "ten", "-1", "1e999", "[", "{", "]", "null", "~", "''", "0", "3.5",
                       "!!python/object:os.system", "*alias", "&a", "\t", "{kind: nope}", "- x"])
    if choice == 0 and lines:  # replace a value
        if ":" in lines[i]:
            key = lines[i].split(":", 1)[0]
            lines[i] = f"{key}: {junk}"
    elif choice == 1 and lines:  # misspell a key
        if ":" in lines[i]:
            key, rest = lines[i].split(":", 1)
            if key.strip():
                pos = rng.randrange(len(key.strip())) + len(key) - len(key.lstrip())
                key = key[:pos] + rng.choice("xqz_") + key[pos + 1:]
            lines[i] = key + ":" + rest
    elif choice == 2 and lines:  # delete a line
        del lines[i]
    elif choice == 3 and lines:  # duplicate a line
        lines.insert(i, lines[i])
    elif choice == 4 and lines:  # break indentation
        lines[i] = " " * rng.randrange(1, 5) + lines[i]
    elif choice == 5:  # truncate
        return text[: rng.randrange(len(text) + 1)]
    else:  # insert junk anywhere
        pos = rng.randrange(len(text) + 1)
        return text[:pos] + junk + text[pos:]
    return "\n".join(lines) + "\n"


SOURCES = [p.read_text() for p in SCENARIOS] + [GOOD]


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, len(SOURCES) - 1), st.integers(0, 2**32 - 1), st.integers(1, 3))
def test_fuzz_only_scenario_error_escapes(tmp_path, source, seed, n_mutations):
    rng = random.Random(seed)
    text = SOURCES[source]
    for _ in range(n_mutations):
        text = _mutations(text, rng)
    path = tmp_path / "fuzz.yaml"
    path.write_text(text)
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert re.match(r"^.+:\d+:\d+: ", str(exc)), str(exc)
