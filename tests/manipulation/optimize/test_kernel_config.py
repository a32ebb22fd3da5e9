"""CHOMP's ``kernel`` setting: left out of the evaluation key at its default, in it otherwise,
and a located scenario error at load when numba is not installed (runs without numba)."""

from __future__ import annotations

import importlib.util
import re

import pytest
import yaml

from tests.test_bounds import MANIPULATION, _located
from toolbox.manipulation.config import ManipulationConfig
from toolbox.manipulation.config_key import config_for_key
from toolbox.manipulation.optimize.config import ChompConfig
from toolbox.scenario import ScenarioError, load_scenario


def _scenario(tmp_path, kernel: str):
    path = tmp_path / "kernel.yaml"
    path.write_text(yaml.safe_dump({**MANIPULATION, "domain": {
        "kind": "manipulation", "optimizer": {"kind": "chomp", "kernel": kernel}}}, sort_keys=False))
    return path


def test_the_default_kernel_leaves_the_evaluation_key_unchanged():
    plain = ManipulationConfig()
    numpy = ManipulationConfig(optimizer=ChompConfig(kernel="numpy"))
    assert config_for_key(numpy) == config_for_key(plain)
    assert "kernel" not in config_for_key(plain)["optimizer"]


def test_the_numba_kernel_enters_the_evaluation_key(monkeypatch):
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: object())  # as if installed
    compiled = ManipulationConfig(optimizer=ChompConfig(kernel="numba"))
    assert config_for_key(compiled)["optimizer"]["kernel"] == "numba"
    assert config_for_key(compiled) != config_for_key(ManipulationConfig())


def test_numba_missing_is_one_located_line_at_load(tmp_path, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "numba" else real(name, *a))
    path = _scenario(tmp_path, "numba")
    expected = _located(path, "domain.optimizer.kernel") + "numba is not installed"
    with pytest.raises(ScenarioError, match="^" + re.escape(expected)) as info:
        load_scenario(path)
    assert len(info.value.problems) == 1, str(info.value)
    assert load_scenario(_scenario(tmp_path, "numpy")).domain.optimizer.kernel == "numpy"


def test_an_unknown_kernel_is_refused_with_the_choices(tmp_path):
    path = _scenario(tmp_path, "cuda")
    with pytest.raises(ScenarioError, match=re.escape(_located(path, "domain.optimizer.kernel"))):
        load_scenario(path)
