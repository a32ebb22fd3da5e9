"""Obstacles as plain data: validation, dicts, pickling and hashing, the SDFormat text."""

import json
import math
import pickle
import re

import numpy as np
import pytest

from tests.manipulation import yaw_boxes_reference as legacy

from toolbox.manipulation.scene.shapes import Box, Cylinder, Sphere, from_dict, obstacles_to_sdf

TURNED = (math.cos(0.3), math.sin(0.3), 0.0, 0.0)  # 0.6 rad about x

ALL_SHAPES = [
    Box("table", (0.5, 0.0, -0.1), (1.2, 1.0, 0.2)),
    Box("wall", (0.1, 0.2, 0.3), (0.1, 0.2, 0.3), quaternion_wxyz=TURNED),
    Cylinder("can", (0.4, -0.1, 0.2), 0.05, 0.3, TURNED),
    Cylinder("post", (0.0, 0.5, 0.0), 0.02, 1.0),
    Sphere("ball", (0.3, 0.3, 0.3), 0.1),
]


def test_a_box_built_as_today_keeps_todays_fields_and_dict():
    for args in [("target", (0.68, 0, 0.06), (0.05, 0.05, 0.12)),
                 ("b", [1, 2, 3], [1, 1, 1], 0.25),
                 ("c", (np.float64(0.1), 0.2, 0.3), (0.4, 0.5, 0.6), np.float64(-1.5))]:
        new, old = Box(*args), legacy.Box(*args)
        assert json.dumps(new.as_dict()) == json.dumps(old.as_dict())
        assert list(new.as_dict()) == ["name", "center_m", "size_m", "yaw_rad"]
        assert from_dict(old.as_dict()) == new and new.is_yaw_only
    assert Box("b", (0, 0, 0), (1, 1, 1), 0.5) == Box("b", (0.0, 0.0, 0.0), (1, 1, 1), yaw_rad=0.5)


@pytest.mark.parametrize("obstacle", ALL_SHAPES, ids=[o.name for o in ALL_SHAPES])
def test_obstacles_round_trip_pickle_and_hash(obstacle):
    again = pickle.loads(pickle.dumps(obstacle))
    assert again == obstacle and hash(again) == hash(obstacle)
    assert from_dict(json.loads(json.dumps(obstacle.as_dict()))) == obstacle
    assert len({obstacle, again}) == 1
    rotation = obstacle.rotation()
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    assert all(isinstance(v, tuple) for v in vars(obstacle).values() if not np.isscalar(v)
               and v is not None)


def test_a_nearly_unit_quaternion_is_normalized_and_its_dict_says_its_shape():
    box = Box("b", (0, 0, 0), (1, 1, 1), quaternion_wxyz=(1.0 + 5e-7, 0, 0, 0))
    assert box.quaternion_wxyz == (1.0, 0.0, 0.0, 0.0)
    assert box.as_dict()["shape"] == "box" and not box.is_yaw_only
    assert Cylinder("c", (0, 0, 0), 1, 1).quaternion_wxyz == (1.0, 0.0, 0.0, 0.0)


BAD = [
    (lambda: Box("b", (0, 0, 0), (1, 0, 1)), "Box 'b': size_m[y] must be a finite number > 0"),
    (lambda: Box("b", (0, math.nan, 0), (1, 1, 1)), "Box 'b': center_m must be 3 finite numbers"),
    (lambda: Box("b", (0, 0), (1, 1, 1)), "Box 'b': center_m must be 3 finite numbers"),
    (lambda: Box("b", "xyz", (1, 1, 1)), "Box 'b': center_m must be a sequence of 3 numbers"),
    (lambda: Box("b", (0, 0, 0), (1, 1, 1), math.inf), "Box 'b': yaw_rad must be a finite"),
    (lambda: Box("b", (0, 0, 0), (1, 1, 1), 0.1, (1, 0, 0, 0)),
     "Box 'b': give yaw_rad or quaternion_wxyz, not both"),
    (lambda: Box("b", (0, 0, 0), (1, 1, 1), quaternion_wxyz=(1, 0, 0, 2e-3)),
     "Box 'b': quaternion_wxyz must have unit norm"),
    (lambda: Box("", (0, 0, 0), (1, 1, 1)), "Box: name must be a non-empty string"),
    (lambda: Cylinder("c", (0, 0, 0), -0.1, 1.0), "Cylinder 'c': radius_m must be a finite number > 0"),
    (lambda: Cylinder("c", (0, 0, 0), 0.1, math.nan), "Cylinder 'c': length_m must be"),
    (lambda: Cylinder("c", (0, 0, 0), 0.1, 1.0, (0, 0, 0, 0)), "Cylinder 'c': quaternion_wxyz"),
    (lambda: Cylinder("c", (0, 0, 0), True, 1.0), "Cylinder 'c': radius_m must be"),
    (lambda: Sphere("s", (0, 0, 0), 0.0), "Sphere 's': radius_m must be a finite number > 0"),
    (lambda: from_dict({"shape": "cone", "name": "k"}), "Obstacle 'k': unknown shape 'cone'"),
    (lambda: from_dict({"shape": ["box"], "name": "k"}), "Obstacle 'k': unknown shape ['box']"),
    (lambda: from_dict({"shape": "sphere", "name": "s", "center_m": [0, 0, 0], "radius": 1}),
     "Sphere 's': unknown field 'radius' (did you mean 'radius_m'?)"),
    (lambda: from_dict({"name": "b", "center_m": [0, 0, 0]}), "Box 'b': missing field(s) ['size_m']"),
]


@pytest.mark.parametrize("build, message", BAD, ids=[m for _, m in BAD])
def test_bad_obstacles_are_refused_naming_the_obstacle_and_field(build, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        build()


def test_yaw_boxes_write_the_same_sdf_as_boxes_to_sdf():
    rng = np.random.default_rng(1)
    specs = [("table", (0.5, 0.0, -0.1), (1.2, 1.0, 0.2), 0.0),
             ("target", (0.68, 0.0, 0.06), (0.05, 0.05, 0.12), 0.0)]
    specs += [(f"clutter_{k}", tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(0.01, 1, 3)),
               float(rng.uniform(-3.2, 3.2))) for k in range(6)]
    old = [legacy.Box(*s) for s in specs]
    new = [Box(*s) for s in specs]
    assert obstacles_to_sdf(new) == legacy.boxes_to_sdf(old)
    assert obstacles_to_sdf(new, "room", "a note") == legacy.boxes_to_sdf(old, "room", "a note")
    assert obstacles_to_sdf([]) == legacy.boxes_to_sdf([])


def test_sdf_refuses_what_would_not_parse():
    with pytest.raises(ValueError, match=re.escape("must be unique in an SDFormat link. Got ['a']")):
        obstacles_to_sdf([Sphere("a", (0, 0, 0), 1), Box("a", (0, 0, 0), (1, 1, 1))])
    with pytest.raises(ValueError, match="cannot contain '--'"):
        obstacles_to_sdf(ALL_SHAPES, note="one -- two")
