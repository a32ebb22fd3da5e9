"""Signed distance to boxes, cylinders and spheres: known answers, finite differences, Drake's
own point queries, and bit-identity with boxes.py on today's yaw-only scenes."""

import pickle

import numpy as np
import pytest

from tests.manipulation import yaw_boxes_reference as legacy
from toolbox.manipulation.scene.obstacles import (
    Box,
    Convex,
    Cylinder,
    ObstacleSet,
    Sphere,
    obstacles_to_sdf,
    signed_distance,
    signed_distance_gradient,
)

# 90° about y, (w, x, y, z): local z (a cylinder's axis) → world +x, local x → world -z
ABOUT_Y = (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0)


def _random_quaternion(rng):
    q = rng.normal(size=4)
    return tuple(float(v) for v in q / np.linalg.norm(q))


def _yaw_scene(rng, n=15):
    return [(f"b{k}", tuple(rng.uniform(-0.6, 0.6, 3)), tuple(rng.uniform(0.05, 0.5, 3)),
             float(rng.uniform(-np.pi, np.pi))) for k in range(n)]


def _mixed_scene(rng):
    return ([Box(f"box{k}", tuple(rng.uniform(-0.5, 0.5, 3)), tuple(rng.uniform(0.1, 0.5, 3)),
                 quaternion_wxyz=_random_quaternion(rng)) for k in range(3)]
            + [Cylinder(f"cyl{k}", tuple(rng.uniform(-0.5, 0.5, 3)), float(rng.uniform(0.05, 0.3)),
                        float(rng.uniform(0.1, 0.6)), _random_quaternion(rng)) for k in range(3)]
            + [Sphere("ball", tuple(rng.uniform(-0.5, 0.5, 3)), 0.2),
               Box("yawed", (0.1, -0.2, 0.3), (0.3, 0.2, 0.1), 0.7)])


def _surface_points(rng, spec):
    """Points on faces, at corners, on edges and just inside / outside a yaw box."""
    _, center, size, yaw = spec
    h = 0.5 * np.array(size)
    signs = rng.choice([-1.0, 1.0], size=(40, 3))
    local = [signs * h,  # corners
             np.where(rng.random((40, 3)) < 0.5, signs * h, rng.uniform(-h, h, (40, 3))),  # faces
             rng.uniform(-h, h, (40, 3)),  # inside
             signs * h * rng.uniform(0.999, 1.001, (40, 3))]  # around the corners
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.concatenate(local) @ rot.T + np.array(center)


def test_yaw_boxes_are_bit_identical_to_boxes_py():
    rng = np.random.default_rng(3)
    specs = _yaw_scene(rng)
    old = legacy.BoxSet.from_boxes([legacy.Box(*s) for s in specs])
    new = ObstacleSet.from_obstacles([Box(*s) for s in specs])
    points = np.concatenate([rng.uniform(-1.2, 1.2, (1260, 3))]
                            + [_surface_points(rng, s) for s in specs])
    for shape in [(-1, 3), (30, -1, 3)]:
        p = points[: 30 * (len(points) // 30)].reshape(shape)
        d_old, g_old = legacy.signed_distance(p, old, with_gradient=True)
        d_new, g_new = signed_distance(p, new, with_gradient=True)
        assert np.array_equal(d_old, d_new) and np.array_equal(g_old, g_new)
        assert np.array_equal(legacy.signed_distance(p, old)[0], signed_distance(p, new)[0])
        assert signed_distance(p, new)[1] is None
    index = rng.integers(0, len(specs), size=len(points))
    assert np.array_equal(legacy.signed_distance_gradient(points, old, index),
                          signed_distance_gradient(points, new, index))
    assert (signed_distance(points, new)[0] < 0).any()  # the inside points were inside


def test_yaw_boxes_in_a_mixed_set_keep_their_bits_and_every_column_its_obstacle():
    rng = np.random.default_rng(4)
    specs = _yaw_scene(rng, 4)
    mixed = _mixed_scene(rng)
    obstacles = [Box(*specs[0])] + mixed[:4] + [Box(*specs[1]), Box(*specs[2])] + mixed[4:]
    obstacles.append(Box(*specs[3]))
    full = ObstacleSet.from_obstacles(obstacles)
    points = rng.uniform(-1.0, 1.0, (7, 50, 3))
    d, g = signed_distance(points, full, with_gradient=True)
    assert d.shape == (7, 50, len(obstacles)) and g.shape == (7, 50, len(obstacles), 3)
    for k, obstacle in enumerate(obstacles):
        d_k, g_k = signed_distance(points, ObstacleSet.from_obstacles([obstacle]), True)
        assert np.array_equal(d[..., k], d_k[..., 0]) and np.array_equal(g[..., k, :], g_k[..., 0, :])
    yaw_columns = [[o.name for o in obstacles].index(spec[0]) for spec in specs]
    old = legacy.BoxSet.from_boxes([legacy.Box(*s) for s in specs])
    assert np.array_equal(d[..., yaw_columns], legacy.signed_distance(points, old)[0])
    flat = points.reshape(-1, 3)
    index = rng.integers(0, len(obstacles), size=len(flat))
    sparse = signed_distance_gradient(flat, full, index)
    dense = g.reshape(-1, len(obstacles), 3)[np.arange(len(flat)), index]
    yawed = [isinstance(o, Box) and o.is_yaw_only for o in obstacles]
    general = ~np.array(yawed)[index]  # boxes.py's dense and sparse differ by an ulp
    np.testing.assert_array_equal(sparse[general], dense[general])
    np.testing.assert_allclose(sparse, dense, rtol=0.0, atol=1e-15)


def test_known_distances_of_turned_shapes():
    box = Box("box", (1.0, 2.0, 3.0), (0.2, 0.4, 0.6), quaternion_wxyz=ABOUT_Y)
    cylinder = Cylinder("cylinder", (0.0, 0.0, 1.0), 0.1, 0.8, ABOUT_Y)  # axis along world x
    sphere = Sphere("sphere", (0.0, -1.0, 0.0), 0.25)
    s = ObstacleSet.from_obstacles([box, cylinder, sphere])
    cases = [  # (point, obstacle, distance, gradient)
        ((1.0 + 0.3 + 0.5, 2.0, 3.0), 0, 0.5, (1, 0, 0)),  # world x is the box's 0.6 side
        ((1.0, 2.0, 3.0 + 0.1 + 0.5), 0, 0.5, (0, 0, 1)),  # world z is the box's 0.2 side
        ((1.0, 2.0, 3.05), 0, -0.05, (0, 0, 1)),
        ((0.2, 0.0, 1.4), 1, 0.3, (0, 0, 1)),  # beside the cylinder's side
        ((0.4 + 0.3, 0.0, 1.0), 1, 0.3, (1, 0, 0)),  # beyond its end
        ((-0.4 - 0.3, 0.1 + 0.4, 1.0), 1, 0.5, (-0.6, 0.8, 0)),  # off the rim
        ((0.0, 0.05, 1.0), 1, -0.05, (0, 1, 0)),
        ((0.35, 0.0, 1.0), 1, -0.05, (1, 0, 0)),  # nearer the end cap than the side
        ((0.0, -1.0, 0.75), 2, 0.5, (0, 0, 1)),
        ((0.0, -1.1, 0.0), 2, -0.15, (0, -1, 0)),
    ]
    points = np.array([c[0] for c in cases])
    d, g = signed_distance(points, s, with_gradient=True)
    rows = np.arange(len(cases))
    index = np.array([c[1] for c in cases])
    np.testing.assert_allclose(d[rows, index], [c[2] for c in cases], atol=1e-12)
    np.testing.assert_allclose(g[rows, index], [c[3] for c in cases], atol=1e-12)
    np.testing.assert_allclose(signed_distance_gradient(points, s, index), g[rows, index])


@pytest.mark.parametrize("point", [(0.0, 0.0, 0.0), (0.0, 0.0, 0.2), (0.0, 0.0, 5.0)],
                         ids=["centre", "on-axis-inside", "on-axis-beyond"])
def test_degenerate_points_have_a_unit_gradient(point):
    obstacles = [Sphere("s", (0.0, 0.0, 0.0), 0.3), Cylinder("c", (0.0, 0.0, 0.0), 0.3, 1.0),
                 Box("b", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
                 Box("q", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), quaternion_wxyz=ABOUT_Y)]
    s = ObstacleSet.from_obstacles(obstacles)
    _, g = signed_distance(np.array([point]), s, with_gradient=True)
    sparse = signed_distance_gradient(np.repeat([point], 4, axis=0), s, np.arange(4))
    assert np.isfinite(g).all()
    np.testing.assert_allclose(np.linalg.norm(g[0], axis=1), 1.0)
    np.testing.assert_array_equal(sparse, g[0])


def test_gradient_matches_finite_differences_away_from_edges():
    rng = np.random.default_rng(5)
    s = ObstacleSet.from_obstacles(_mixed_scene(rng))
    points = rng.uniform(-1.0, 1.0, (400, 3))
    _, g = signed_distance(points, s, with_gradient=True)
    step = 1e-6
    numeric = np.stack([(signed_distance(points + step * e, s)[0]
                         - signed_distance(points - step * e, s)[0]) / (2 * step)
                        for e in np.eye(3)], axis=-1)
    smooth = np.abs(np.linalg.norm(numeric, axis=-1) - 1.0) < 1e-6  # a ridge averages two faces
    assert smooth.mean() > 0.9
    np.testing.assert_allclose(g[smooth], numeric[smooth], atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(g, axis=-1), 1.0)


_ALIVE: list = []


def _drake_scene(obstacles):
    from pydrake.geometry import Role
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(obstacles_to_sdf(obstacles, "scene"), "sdf")
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    ids = {inspector.GetName(g).split("::")[-1]: g
           for g in inspector.GetAllGeometryIds(Role.kProximity)}
    _ALIVE.append((diagram, context))  # the query object reads them: keep them alive
    return query, inspector, ids


def test_distances_and_gradients_match_drakes_point_queries():
    rng = np.random.default_rng(6)
    obstacles = _mixed_scene(rng)
    query, _, ids = _drake_scene(obstacles)
    name_of = {g: name for name, g in ids.items()}
    column = {o.name: k for k, o in enumerate(obstacles)}
    s = ObstacleSet.from_obstacles(obstacles)
    points = rng.uniform(-0.8, 0.8, (300, 3))
    d, g = signed_distance(points, s, with_gradient=True)
    compared = inside = 0
    for m, p in enumerate(points):
        for answer in query.ComputeSignedDistanceToPoint(p, 10.0):
            k = column[name_of[answer.id_G]]
            assert d[m, k] == pytest.approx(answer.distance, abs=1e-9)
            if answer.distance > 1e-6:  # outside, the gradient is unique
                np.testing.assert_allclose(g[m, k], answer.grad_W.ravel(), atol=1e-7)
            compared += 1
            inside += answer.distance < 0
    assert compared == len(points) * len(obstacles) and inside > 10


def test_sdf_poses_and_shapes_are_what_drake_parses():
    from pydrake.geometry import Box as DrakeBox
    from pydrake.geometry import Cylinder as DrakeCylinder
    from pydrake.geometry import Sphere as DrakeSphere

    rng = np.random.default_rng(7)
    obstacles = _mixed_scene(rng) + [Box("table", (0.5, 0.25, -0.125), (1.5, 1.25, 0.25), 0.125)]
    _, inspector, ids = _drake_scene(obstacles)
    assert sorted(ids) == sorted(o.name for o in obstacles)
    for obstacle in obstacles:
        X_LG = inspector.GetPoseInFrame(ids[obstacle.name])  # the static link is at the origin
        np.testing.assert_allclose(X_LG.translation(), obstacle.center_m, atol=1e-9)
        np.testing.assert_allclose(X_LG.rotation().matrix(), obstacle.rotation(), atol=1e-9)
        shape = inspector.GetShape(ids[obstacle.name])
        if isinstance(obstacle, Box):
            assert isinstance(shape, DrakeBox)
            np.testing.assert_allclose(shape.size(), obstacle.size_m, atol=1e-12)
        elif isinstance(obstacle, Cylinder):
            assert isinstance(shape, DrakeCylinder)
            assert (shape.radius(), shape.length()) == (obstacle.radius_m, obstacle.length_m)
        else:
            assert isinstance(shape, DrakeSphere) and shape.radius() == obstacle.radius_m


def test_rotation_matches_drakes_quaternion_and_boxes_py_yaw():
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix

    rng = np.random.default_rng(8)
    for _ in range(20):
        q = _random_quaternion(rng)
        np.testing.assert_allclose(Cylinder("c", (0, 0, 0), 1, 1, q).rotation(),
                                   RotationMatrix(Quaternion(*q)).matrix(), atol=1e-12)
    specs = _yaw_scene(rng, 5)
    old = legacy.BoxSet.from_boxes([legacy.Box(*s) for s in specs])
    assert np.array_equal(np.stack([Box(*s).rotation() for s in specs]), old.rotations)


def test_sets_pickle_and_empty_sets_answer_empty():
    rng = np.random.default_rng(9)
    s = ObstacleSet.from_obstacles(_mixed_scene(rng))
    points = rng.uniform(-1.0, 1.0, (20, 3))
    again = pickle.loads(pickle.dumps(s))
    assert again.obstacles == s.obstacles and len(again) == len(s) == 8
    assert np.array_equal(signed_distance(points, again, True)[1], signed_distance(points, s, True)[1])
    empty = ObstacleSet.from_obstacles([])
    d, g = signed_distance(points.reshape(4, 5, 3), empty, with_gradient=True)
    assert d.shape == (4, 5, 0) and g.shape == (4, 5, 0, 3) and len(empty) == 0
    assert signed_distance_gradient(points[:0], s, np.zeros(0, int)).shape == (0, 3)


def test_a_set_takes_only_obstacles():
    with pytest.raises(ValueError, match="Obstacle 1 must be a Box, Cylinder, Sphere or Convex"):
        ObstacleSet.from_obstacles([Sphere("s", (0, 0, 0), 1.0),
                                    legacy.Box("old", (0, 0, 0), (1, 1, 1))])


def test_distance_alone_has_the_bits_of_the_distance_with_its_gradient():
    """The hot path (no gradient, in place) and the general expressions agree bit for bit."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        obstacles = ObstacleSet.from_obstacles(_mixed_scene(rng))
        points = rng.uniform(-0.8, 0.8, size=(30, 11, 3))
        alone, _ = signed_distance(points, obstacles)
        with_gradient, _ = signed_distance(points, obstacles, with_gradient=True)
        assert alone.shape == (30, 11, len(obstacles))
        assert np.array_equal(alone, with_gradient)


def test_a_convex_hull_is_exact_inside_a_lower_bound_outside_and_its_gradient_a_face_normal():
    """A unit cube as a Convex: inside (and straight out of a face) the box's exact distance;
    beyond an edge or a corner at most it; the sparse gradient equals the dense one."""
    rng = np.random.default_rng(8)
    corners = [(x, y, z) for x in (-0.2, 0.2) for y in (-0.1, 0.1) for z in (-0.05, 0.05)]
    q = _random_quaternion(rng)
    hull = Convex("crate", (0.3, -0.1, 0.4), corners, "crate.obj", quaternion_wxyz=q)
    box = Box("crate", (0.3, -0.1, 0.4), (0.4, 0.2, 0.1), quaternion_wxyz=q)
    points = np.array(hull.center_m) + rng.uniform(-0.35, 0.35, (600, 3))
    ours, grad = signed_distance(points, ObstacleSet.from_obstacles([hull]), with_gradient=True)
    exact, _ = signed_distance(points, ObstacleSet.from_obstacles([box]))
    local = (points - hull.center_m) @ hull.rotation()
    in_slab = (np.abs(local) <= [0.2, 0.1, 0.05]).sum(axis=1) >= 2  # nearest point on a face
    assert (exact[:, 0] < 0).sum() > 5 and in_slab.sum() > 50
    np.testing.assert_allclose(ours[in_slab, 0], exact[in_slab, 0], atol=1e-12)
    assert np.all(ours[:, 0] <= exact[:, 0] + 1e-12)
    np.testing.assert_allclose(np.linalg.norm(grad[:, 0], axis=1), 1.0)
    sparse = signed_distance_gradient(points, ObstacleSet.from_obstacles([box, hull]),
                                      np.ones(len(points), dtype=int))
    np.testing.assert_allclose(sparse, grad[:, 0], atol=1e-12)
    assert pickle.loads(pickle.dumps(hull)) == hull
