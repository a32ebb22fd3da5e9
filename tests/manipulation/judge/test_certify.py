"""Certified success against brute force: no false success, on grazing edges either.

The reference is an independent check: a separately built plant and checker with zero
padding, sampling the edge every 0.0005 rad (CheckEdgeCollisionFree, environment and self
collision). The old 0.02 rad sampled check misses the thin contact built here; the
certificate does not.
"""

import numpy as np
import pytest

from toolbox.manipulation.scene.obstacles import Box
from toolbox.manipulation.judge.certify import Certifier, certify
from toolbox.manipulation.robot.motion_bound import arm_motion_bound
from toolbox.manipulation.judge.config import CertificationConfig
from toolbox.manipulation.scene.obstacles import obstacles_to_sdf as boxes_to_sdf
from toolbox.manipulation.robot.plant import build_scene_model

BRUTE_STEP_RAD = 0.0005
#: the arm reaching forward, swung by joint 1 past a post whose vertical edge faces the base
Q_MID = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0])
SWING = np.array([0.2, 0, 0, 0, 0, 0, 0])
POST_AZIMUTH_RAD = 0.0185  # the contact falls halfway between two 0.02 rad samples
POST_RADIUS_PENETRATING_M = 0.7335850312840193  # 0.3 mm deep, over a few mrad of the swing
POST_RADIUS_GRAZING_M = 0.7343851680401713  # 0.5 mm clear at the closest
#: edges between two self-collision-free postures that pass through self collision
SELF_COLLIDING = [
    ([1.309, 1.963, 2.792, 1.87, 1.064, -1.406, -0.994],
     [1.379, 2.094, 1.839, 2.094, -1.208, -2.042, -1.591]),
    ([-0.639, 1.777, -0.456, -1.434, 2.068, -1.924, -2.081],
     [0.512, 1.87, 1.095, -2.094, 2.815, -1.199, -3.006]),
]


def _post_sdf(radius_m: float) -> str:
    c = (radius_m * np.cos(POST_AZIMUTH_RAD), radius_m * np.sin(POST_AZIMUTH_RAD), 0.45)
    post = Box("post", tuple(float(x) for x in c), (0.03, 0.03, 0.3), POST_AZIMUTH_RAD + np.pi / 4)
    return boxes_to_sdf([post])


def brute_free(sdf: str | None, qa, qb) -> bool:
    return build_scene_model(sdf, BRUTE_STEP_RAD).checker.CheckEdgeCollisionFree(qa, qb)


def test_the_motion_bound_covers_every_point_of_the_arm(kin):
    """Path length of points of each link's geometry (world, and relative to every link below
    it) never exceeds the bound; and the bound is not vacuous."""
    bound = arm_motion_bound()
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(60):
        q = rng.uniform(kin.q_lower, kin.q_upper)
        delta = rng.normal(0.0, 0.3, 7)
        poses = kin.link_poses(q + np.linspace(0.0, 1.0, 41)[:, None] * delta)  # (T, 8, 4, 4)
        for k, points, radius in bound.support:
            push = rng.normal(size=points.shape)
            local = points + radius * push / np.linalg.norm(push, axis=1, keepdims=True)
            world = np.einsum("tij,pj->tpi", poses[:, k, :3, :3], local) + poses[:, k, None, :3, 3]
            for a in range(k):  # a = 0 is the world (the base does not move)
                X = poses[:, a]
                rel = np.einsum("tji,tpj->tpi", X[:, :3, :3], world - X[:, None, :3, 3])
                travelled = np.linalg.norm(np.diff(rel, axis=0), axis=2).sum(axis=0).max()
                limit = bound.R[a:k, k] @ np.abs(delta[a:k])
                assert travelled <= limit + 1e-9
                ratios.append(travelled / limit)
    assert max(ratios) > 0.5  # some motion comes close to the bound


def test_a_thin_contact_the_sampled_check_misses_is_not_certified():
    qa, qb = Q_MID - SWING, Q_MID + SWING
    sdf = _post_sdf(POST_RADIUS_PENETRATING_M)
    model = build_scene_model(sdf, 0.02)
    assert model.checker.CheckEdgeCollisionFree(qa, qb)  # the old 0.02 rad check: "free"
    assert not brute_free(sdf, qa, qb)  # but it collides
    result = certify(model, np.stack([qa, qb]))
    assert not result.success and result.status.startswith("collision")
    assert result.closest_m < 0.0


def test_a_grazing_free_edge_is_proven():
    qa, qb = Q_MID - SWING, Q_MID + SWING
    sdf = _post_sdf(POST_RADIUS_GRAZING_M)
    model = build_scene_model(sdf, 0.02)
    assert brute_free(sdf, qa, qb)
    result = certify(model, np.stack([qa, qb]))
    assert result.success, result.status
    assert 0.0 < result.closest_m < 0.001  # it did pass within a millimetre


def test_self_collision_between_free_postures_is_caught():
    model = build_scene_model(None, 0.02)
    for qa, qb in SELF_COLLIDING:
        qa, qb = np.array(qa), np.array(qb)
        assert model.checker.CheckConfigCollisionFree(qa) and model.checker.CheckConfigCollisionFree(qb)
        assert not brute_free(None, qa, qb)
        result = certify(model, np.stack([qa, qb]))
        assert not result.success and result.first_bad_edge == 0


@pytest.mark.parametrize("scene_kind", ["known_box", "no_obstacles"])
def test_no_false_success_on_random_edges(scene_kind, known_scene, kin):
    """Random edges near the known scene's box (or big motions with self collision): every
    certified edge is free under brute force, and the certificate is not timid."""
    scene, _ = known_scene
    sdf = scene.to_sdf() if scene_kind == "known_box" else None
    model = build_scene_model(sdf, 0.02)
    brute = build_scene_model(sdf, BRUTE_STEP_RAD).checker
    rng = np.random.default_rng(5)
    outcomes = []
    if scene_kind == "known_box":
        line = scene.q_start + np.linspace(0, 1, 201)[:, None] * (scene.q_goal - scene.q_start)
        hit = np.flatnonzero([not brute.CheckConfigCollisionFree(q) for q in line])
        before, after = line[hit[0] - 1], line[hit[-1] + 1]
    while len(outcomes) < 40:
        if scene_kind == "known_box":  # hops over the box the straight line hits, perturbed
            qa, qb = before + rng.normal(0, 0.15, 7), after + rng.normal(0, 0.15, 7)
        else:  # near edges known to pass through self collision
            qa, qb = (np.array(q) for q in SELF_COLLIDING[len(outcomes) % 2])
            qa, qb = qa + rng.normal(0, 0.2, 7), qb + rng.normal(0, 0.2, 7)
        qa, qb = np.clip(qa, kin.q_lower, kin.q_upper), np.clip(qb, kin.q_lower, kin.q_upper)
        if not (brute.CheckConfigCollisionFree(qa) and brute.CheckConfigCollisionFree(qb)):
            continue
        proven = certify(model, np.stack([qa, qb])).success
        free = brute.CheckEdgeCollisionFree(qa, qb)
        assert free or not proven, "certified an edge that collides"
        outcomes.append((proven, free))
    proven, free = sum(p for p, _ in outcomes), sum(f for _, f in outcomes)
    assert 5 <= free <= 35  # a mix of colliding and free edges
    assert proven >= free - 3  # the certificate proves nearly every free edge


def test_joint_limits_order_and_proven_sub_segments(known_scene, kin):
    scene, model = known_scene
    still = np.repeat(scene.q_start[None], 3, axis=0)
    beyond = still.copy()
    beyond[1, 6] = kin.q_upper[6] + 0.1
    assert certify(model, beyond).status == "joint limits violated"
    with pytest.raises(ValueError, match="permutation"):
        certify(model, still, edge_order=np.array([0, 0]))
    single = certify(model, scene.q_start[None])
    assert single.success
    # an edge on a proven segment costs no query
    certifier = Certifier(model, CertificationConfig())
    qa = scene.q_start
    qb = qa + np.array([0.05, -0.05, 0, 0.05, 0, 0, 0])
    assert certify(certifier, np.stack([qa, qb])).success
    inner = certify(certifier, np.stack([qa + 0.25 * (qb - qa), qa + 0.75 * (qb - qa)]))
    assert inner.success and inner.queries == 0


def test_budget_and_min_step_end_a_proof_as_not_certified():
    qa, qb = Q_MID - SWING, Q_MID + SWING
    model = build_scene_model(_post_sdf(POST_RADIUS_GRAZING_M), 0.02)
    tight = certify(model, np.stack([qa, qb]), CertificationConfig(max_queries=3))
    assert not tight.success and "budget" in tight.status
    coarse = certify(model, np.stack([qa, qb]), CertificationConfig(min_step_rad=0.05))
    assert not coarse.success and "unproven" in coarse.status
