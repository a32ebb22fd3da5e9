"""Reading YAML: libyaml's composer where it composes within the limits, the Python composer
(which locates every problem) otherwise; both give the same data."""

import pytest
import yaml

from toolbox.scenario import reading
from toolbox.scenario.model import ScenarioError

from pathlib import Path

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml"))


def _python_data(path: Path):
    loader = reading._Loader(path.read_text())
    try:
        root = loader.get_single_node()
        return None if root is None else reading._Builder(loader).data(root, [])
    finally:
        loader.dispose()


def _moveit_scene(n: int) -> str:
    objects = "".join(
        f"    - id: box{i}\n      primitives:\n        - type: box\n          dimensions: [0.1, 0.2, 0.3]\n"
        f"      primitive_poses:\n        - position: [{i * 1e-3}, 0.5, 1e-2]\n"
        f"          orientation: [0, 0, 0, 1]\n" for i in range(n))
    return f"world:\n  collision_objects:\n{objects}"


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.name for p in SCENARIOS])
def test_every_shipped_scenario_reads_the_same_through_libyaml(path, monkeypatch):
    expected = _python_data(path)
    monkeypatch.setattr(reading, "_Loader", None)  # the Python composer is not used
    assert reading.read_yaml(path)[1] == expected


def test_a_large_planning_scene_is_composed_by_libyaml_with_the_same_data(tmp_path, monkeypatch):
    path = tmp_path / "scene.yaml"
    path.write_text(_moveit_scene(1000))
    expected = _python_data(path)
    monkeypatch.setattr(reading, "_Loader", None)
    data = reading.read_yaml(path)[1]
    assert data == expected and len(data["world"]["collision_objects"]) == 1000
    assert data["world"]["collision_objects"][3]["primitive_poses"][0]["position"] == [0.003, 0.5, 0.01]


@pytest.mark.parametrize("text", [
    "a: &x {b: [1, 2, *y]}\n",                     # an unknown alias: libyaml refuses
    "a: 1\na: 2\n",                                 # duplicate keys: the builder refuses
    "a: !!python/object:os.system {}\n",            # a tag: the builder refuses
    "a: [" * 70 + "]" * 70 + "\n",                  # deeper than the limit: the Python composer says where
    "a:\n  - \x07\n",                               # a control character
    "a: *\n",                                       # broken syntax
], ids=["unknown-alias", "duplicate", "tag", "deep", "control", "syntax"])
def test_a_problem_is_the_same_located_line_whichever_composer_sees_it(tmp_path, text, monkeypatch):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as fast:
        reading.read_yaml(path)
    monkeypatch.setattr(reading, "_fast_root", lambda text: (None, None))
    with pytest.raises(ScenarioError) as slow:
        reading.read_yaml(path)
    assert str(fast.value) == str(slow.value)


def test_anchors_and_aliases_read_the_same(tmp_path, monkeypatch):
    path = tmp_path / "s.yaml"
    path.write_text("base: &b {x: 1, y: [2, 3]}\nuse: [*b, *b]\nn: 1e-3\n")
    expected = _python_data(path)
    monkeypatch.setattr(reading, "_Loader", None)
    assert reading.read_yaml(path)[1] == expected == {
        "base": {"x": 1, "y": [2, 3]}, "use": [{"x": 1, "y": [2, 3]}] * 2, "n": 1e-3}


def test_the_limits_count_as_the_python_composer_counts():
    root = yaml.compose("a: &x [1, 2]\nb: *x\nc: [[[]]]\n", Loader=reading._CLoader)
    assert reading._within_limits(root)
    deep = yaml.compose("a: " + "[" * (reading.MAX_DEPTH + 1) + "]" * (reading.MAX_DEPTH + 1), Loader=reading._CLoader)
    assert not reading._within_limits(deep)
