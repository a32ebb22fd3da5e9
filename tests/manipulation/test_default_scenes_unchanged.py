"""The quickstart's procedural scenes are bit-identical to the ones sampled before scenes
could hold fixed obstacles (``data/quickstart_scenes_reference.json`` was written by the code
of that time, on Drake 1.51.1 and 1.58.0): same obstacles and start to the last bit; the goal
(an IK solution) and the SDFormat text too on the Drake versions it was recorded with, and
within 1e-3 rad on any other."""

import hashlib
import importlib.metadata
import json
from pathlib import Path

import numpy as np
import pytest

from toolbox.evaluation import environment_seed
from toolbox.manipulation.scene.procedural import sample_scene
from toolbox.scenario.loading import load_scenario

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = json.loads((Path(__file__).parent / "data" / "quickstart_scenes_reference.json").read_text())
DRAKE = importlib.metadata.version("drake")


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(ROOT / REFERENCE["scenario"])


@pytest.mark.parametrize("expected", REFERENCE["scenes"],
                         ids=[f"{s['split']}_{s['index']}" for s in REFERENCE["scenes"]])
def test_default_scenes_are_bit_identical(scenario, expected):
    split, index = expected["split"], expected["index"]
    scene, _ = sample_scene(scenario.domain, split, index,
                            environment_seed(scenario.random_seed, split, index))
    assert scene.family == expected["family"]
    assert [b.as_dict() for b in scene.boxes] == expected["boxes"]
    assert [float(x).hex() for x in scene.q_start] == expected["q_start"]
    recorded = expected["by_drake"].get(DRAKE)
    if recorded is None:  # another Drake: its SNOPT may end the IK a few ulps elsewhere
        goals = [[float.fromhex(x) for x in r["q_goal"]] for r in expected["by_drake"].values()]
        np.testing.assert_allclose(scene.q_goal, goals[0], atol=1e-3)
        return
    assert [float(x).hex() for x in scene.q_goal] == recorded["q_goal"]
    assert hashlib.sha256(scene.to_sdf().encode()).hexdigest() == recorded["sdf_sha256"]
