"""CHOMP's ``kernel`` setting: left out of the evaluation key at every value, and a located
scenario error (exit 2 from the check command) when numba cannot import (runs without numba)."""

from __future__ import annotations

import re
import sys
import types

import pytest
import yaml

from tests.test_bounds import MANIPULATION, _located
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.config_key import config_for_key
from toolbox.manipulation.optimize.config import ChompConfig, KinematicTrajoptConfig
from toolbox.scenario import ScenarioError, load_scenario
from toolbox.scenario.__main__ import main


def _scenario(tmp_path, kernel: str):
    path = tmp_path / "kernel.yaml"
    path.write_text(yaml.safe_dump({**MANIPULATION, "domain": {
        "kind": "manipulation", "optimizer": {"kind": "chomp", "kernel": kernel}}}, sort_keys=False))
    return path


def test_no_kernel_enters_the_evaluation_key(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", types.ModuleType("numba"))  # as if installed
    plain = ManipulationConfig()
    for kernel in ("numpy", "numba"):
        config = ManipulationConfig(optimizer=ChompConfig(kernel=kernel))
        assert config_for_key(config) == config_for_key(plain)
        assert "kernel" not in config_for_key(config)["optimizer"]
    trajopt = ManipulationConfig(optimizer=KinematicTrajoptConfig())
    assert "kernel" not in config_for_key(trajopt)["optimizer"]
    assert config_for_key(trajopt) != config_for_key(plain)


def test_numba_missing_is_one_located_line_at_load(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # every import of numba fails
    path = _scenario(tmp_path, "numba")
    expected = _located(path, "domain.optimizer.kernel") + "numba cannot be imported ("
    with pytest.raises(ScenarioError, match="^" + re.escape(expected)) as info:
        load_scenario(path)
    assert len(info.value.problems) == 1, str(info.value)
    assert "kernel: numpy" in str(info.value)
    assert load_scenario(_scenario(tmp_path, "numpy")).domain.optimizer.kernel == "numpy"


def test_the_check_command_exits_2_with_the_located_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "numba", None)
    path = _scenario(tmp_path, "numba")
    assert main(["check", str(path)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.startswith(_located(path, "domain.optimizer.kernel"))
    assert len(out.err.splitlines()) == 1


def test_an_unknown_kernel_is_refused_with_the_choices(tmp_path):
    path = _scenario(tmp_path, "cuda")
    with pytest.raises(ScenarioError, match=re.escape(_located(path, "domain.optimizer.kernel"))):
        load_scenario(path)
