"""CHOMP's compiled kinematics against the numpy reference: link poses, sphere centres and the
chain rule for the iiwa (every joint about +z) and a toy arm (joints about x, y, a tilted axis
and a prismatic joint), NaN configurations included."""

from __future__ import annotations

import numpy as np
import pytest

from tests.manipulation.optimize.test_kernels import _close
from tests.manipulation.toy_robots import write_toy_robots
from toolbox.manipulation.optimize import chain_kernels, chomp
from toolbox.manipulation.robot.chain import arm_kinematics
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.kinematics import points_on_links


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    urdf, _ = write_toy_robots(tmp_path_factory.mktemp("robots"))
    return arm_kinematics(RobotConfig(model=str(urdf), base_link="base", tool_frame="tool",
                                      base_pose=(0.1, -0.2, 0.3, 0.0, 0.0, 0.4),
                                      held_positions={"finger_joint": 0.02},
                                      joints=("j1", "j2", "j3", "j4")))


def _q(kin, n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).uniform(kin.q_lower, kin.q_upper, size=(n, kin.n_joints))
    q[3, 1] = np.nan
    return q


@pytest.mark.parametrize("arm", ["iiwa", "toy"])
def test_poses_centres_and_the_chain_rule_are_the_references(kin, toy, arm):
    kin = toy if arm == "toy" else kin
    assert set(kin._motion) == ({"z", "axis", "prismatic"} if arm == "toy" else {"z"})
    q = _q(kin, 40, 5)
    poses = kin.link_poses(q)
    compiled = chain_kernels.link_poses(kin, q)
    _close(compiled, poses)
    assert np.isnan(compiled[3, 2:]).any() and not np.isnan(compiled[3, :2]).any()
    # points fixed in links: the same products summed in the same order, bit for bit
    centers = kin.sphere_centers(None, poses)
    np.testing.assert_array_equal(chain_kernels.sphere_centers(kin, poses), centers)
    np.testing.assert_array_equal(chain_kernels.points(poses, [1, 0, kin.n_joints], np.eye(3)),
                                  points_on_links(poses, np.array([1, 0, kin.n_joints]), np.eye(3)))
    v = np.random.default_rng(6).normal(size=centers.shape)
    v[:, ::3] = 0.0  # spheres without a force
    _close(chain_kernels.joint_gradient(kin, poses, centers, v),
           chomp._joint_gradient(kin, poses, centers, v))
    assert np.isnan(chain_kernels.joint_gradient(kin, poses, centers, v)[3]).all()


def test_a_single_configuration_and_a_batch_of_none(kin):
    q = _q(kin, 4, 1)[0]
    _close(chain_kernels.link_poses(kin, q), kin.link_poses(q))
    empty = chain_kernels.link_poses(kin, np.zeros((0, kin.n_joints)))
    assert empty.shape == (0, kin.n_joints + 1, 4, 4)
    centers = chain_kernels.sphere_centers(kin, empty)
    assert centers.shape == (0, len(kin.sphere_radius), 3)
    assert chain_kernels.joint_gradient(kin, empty, centers, centers).shape == (0, kin.n_joints)
