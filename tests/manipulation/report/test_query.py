"""The recording of a query: the listed seeds, the hand's start and goal marked; when no seed
succeeded the arm stands at its start (not at the zero configuration)."""

from types import SimpleNamespace

import numpy as np

from tests.report import meshcat_file
from toolbox.manipulation.domain import ManipulationDomain
from toolbox.manipulation.report.query import record_query


def test_a_failed_query_shows_the_arm_at_its_start_and_marks_start_and_goal(known_scene, small_config,
                                                                             kin, tmp_path):
    scene, _ = known_scene
    domain = ManipulationDomain(small_config, random_seed=0)
    listed = domain.action_ids()[:2]
    result = SimpleNamespace(actions=listed, tried=listed, action=None, success=False, trajectory=None)
    out = record_query(domain, scene, result, tmp_path / "q.html")
    paths = {path for path, _, _ in meshcat_file.objects(out)}
    assert {"/drake/markers/start", "/drake/markers/goal"} <= paths
    assert "/drake/routes/5_executed" not in paths and "none succeeded" in out.read_text()
    placed = {c["path"]: np.array(c["matrix"][12:15]) for c in meshcat_file.commands(out)
              if c.get("type") == "set_transform"}
    np.testing.assert_allclose(placed["/drake/markers/start"], kin.tool_positions(scene.q_start[None])[0])
    links = [p for path, p in placed.items() if path.count("/") == 4 and path.startswith("/drake/scene/toolbox_iiwa14/")]
    at_start = kin.link_poses(scene.q_start[None])[0, :, :3, 3]
    at_zero = kin.link_poses(np.zeros((1, kin.n_joints)))[0, :, :3, 3]

    def matched(poses):
        return sum(np.linalg.norm(poses - p, axis=1).min() < 1e-6 for p in links)

    # every joint's link where the arm's start puts it (the welded gripper is not among the poses)
    assert matched(at_start) >= kin.n_joints > matched(at_zero)
