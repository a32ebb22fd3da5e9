"""The OMPL fallback plans around the known scene's box; the result passes the dense check."""

import numpy as np

from toolbox.manipulation.collision import dense_check, execution_time_s
from toolbox.manipulation.config import FallbackConfig
from toolbox.manipulation.fallback import plan


def test_rrtconnect_plans_around_the_box(known_scene, kin, small_config):
    scene, model = known_scene
    assert not model.checker.CheckEdgeCollisionFree(scene.q_start, scene.q_goal)
    result = plan(model, scene.q_start, scene.q_goal, kin.q_lower, kin.q_upper,
                  FallbackConfig(time_limit_s=5.0), small_config.dense_check_step_rad)
    assert result.success, result.status
    traj = result.trajectory
    np.testing.assert_allclose(traj[0], scene.q_start)
    np.testing.assert_allclose(traj[-1], scene.q_goal)
    assert dense_check(model, traj, kin.q_lower, kin.q_upper).success
    assert result.execution_time_s == execution_time_s(traj)
    assert result.plan_time_s > 0.0
