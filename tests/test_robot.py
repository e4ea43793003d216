"""Physics sanity of the Go1 model: mass, standing, limits."""

import mujoco
import numpy as np
import torch

from esparkour.world.config import RobotConfig
from esparkour.world.robot import JOINTS, robot_spec
from tests.conftest import make_test_env


def test_total_mass_matches_go1():
    model = robot_spec(RobotConfig()).compile()
    assert abs(model.body_mass.sum() - 12.74) / 12.74 < 0.01


def test_holds_default_pose_on_flat_ground_for_5_seconds(flat_env):
    env = flat_env
    zeros = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(int(5.0 / env.dt)):
        _, _, done, _ = env.step(zeros)
        assert not done.any(), "robot fell or was reset while holding its default pose"
    s = env.state
    assert np.all(np.abs(s.roll) < 0.05) and np.all(np.abs(s.pitch) < 0.05)
    assert np.all(s.base_pos[:, 2] > 0.25), s.base_pos[:, 2]
    assert np.abs(s.dof_pos - env.default_pose).max() < 0.2  # PD sag under the 12.7 kg load, no collapse
    assert np.all(s.foot_contact), "all four feet should carry the standing robot"


def test_joint_and_torque_limits_hold_under_random_actions():
    """Torques are clipped exactly; MuJoCo joint limits are soft, so allow a small transient overshoot."""
    env = make_test_env(num_envs=16, randomize=False)
    cfg = RobotConfig()
    torque_limit = np.tile(cfg.torque_limits, 4)  # hip, thigh, calf of each leg
    m = env.model
    ranges = np.array([m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in JOINTS])
    gen = torch.Generator().manual_seed(0)
    for _ in range(150):
        env.step(torch.randn(env.num_envs, env.num_actions, generator=gen) * 1.5)
        assert np.all(np.abs(env.torques) <= torque_limit + 1e-6)
        q = env.physics.qpos[:, 7:]
        assert np.all(q >= ranges[:, 0] - 0.03) and np.all(q <= ranges[:, 1] + 0.03)
