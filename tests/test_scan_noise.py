"""env.scan_noise: the teacher actor's scandots degraded as a student's estimate is, the critic's left true."""

import numpy as np
import pytest
import torch

from esparkour.envs.config import EnvConfig, ScanNoiseConfig
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.envs.scan_noise import ScanNoise, blur_matrices
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

K = 132


def _observations(**noise) -> tuple[torch.Tensor, torch.Tensor]:
    """The scandots of 4 robots moved 2 m down their hurdle and step tracks, where obstacles lie in the grid."""
    env = ParkourEnv(
        4,
        EnvConfig(scan_noise=ScanNoiseConfig(**noise)),
        RobotConfig(),
        TerrainConfig(types=["hurdle", "step"], num_levels=2),
        SimConfig(nthread=1),
        seed=3,
    )
    env.physics.qpos[:, 0] += 2.0
    env.state = env._read_state()
    obs = env._observations()
    return obs["policy"][:, PROPRIO_DIM:], obs["critic"][:, PROPRIO_DIM : PROPRIO_DIM + K]


def test_the_critic_keeps_the_truth_and_a_neutral_degradation_changes_nothing():
    seen, truth = _observations(
        episode_fraction=1.0, shift_m=[0.0, 0.0], blur_cells=[0.0, 0.0], gain=[1.0, 1.0], std=0.0
    )
    assert torch.equal(seen, truth)
    noisy, truth_too = _observations(episode_fraction=1.0, std=0.05)
    assert torch.equal(truth_too, truth), "the env's own draws are as without the noise: it has its own random stream"
    assert not torch.allclose(noisy, truth, atol=0.01)


def test_a_shift_of_one_row_reads_the_next_row_of_the_truth():
    shifted, truth = _observations(
        episode_fraction=1.0, shift_m=[0.15, 0.15], blur_cells=[0.0, 0.0], gain=[1.0, 1.0], std=0.0
    )
    rows, truth_rows = shifted.reshape(4, 12, 11), truth.reshape(4, 12, 11)
    assert torch.allclose(rows[:, :-1], truth_rows[:, 1:], atol=1e-5), "the grid read 0.15 m (one row) further ahead"
    assert (truth_rows[:, 1:] - truth_rows[:, :-1]).abs().max() > 0.05, "rows that differ, so the test can fail"


def test_blur_gain_and_noise_against_hand_computed_values():
    assert np.allclose(blur_matrices(np.array([0.0]), 3)[0], np.eye(3))
    w = np.exp(-0.5)  # neighbours at one sigma
    expected = np.array([[1, w, np.exp(-2)], [w, 1, w], [np.exp(-2), w, 1]])
    assert np.allclose(blur_matrices(np.array([1.0]), 3)[0], expected / expected.sum(1, keepdims=True))

    noise = ScanNoise(
        ScanNoiseConfig(episode_fraction=1.0, shift_m=[0, 0], blur_cells=[0, 0], gain=[0.5, 0.5], std=0.0), 2, 3, 0
    )
    noise.reset(np.arange(2), np.zeros(2, dtype=int))
    values = np.array([[0.0, 0.0, -0.2], [0.1, 0.1, 0.5]])  # one column of 3 rows each: a bar, then a pit
    assert np.allclose(noise.apply(values, np.zeros(2, dtype=int)), [[0.0, 0.0, -0.1], [0.1, 0.1, 0.3]]), (
        "deviations from the median halved"
    )

    clean = ScanNoise(ScanNoiseConfig(episode_fraction=0.0), 2, 3, 0)
    clean.reset(np.arange(2), np.zeros(2, dtype=int))
    assert np.array_equal(clean.apply(values, np.zeros(2, dtype=int)), values) and not clean.cfg.enabled


@pytest.mark.parametrize("key, value", [("episode_fraction", 1.5), ("gain", [1.0, 0.5]), ("shift_m", [0.1])])
def test_bad_ranges_are_refused_by_name(key, value):
    with pytest.raises(ValueError, match=f"env.scan_noise.{key}"):
        ScanNoiseConfig(**{key: value})
