"""env.scan_noise.model: a student's scandot errors fitted as a linear-Gaussian model, and drawn for the teacher's
actor."""

import numpy as np
import pytest
import torch

from esparkour.envs.config import EnvConfig, ScanNoiseConfig
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.envs.scan_error_model import (
    FittedScanErrors,
    ScanErrorModel,
    fit_error_model,
)
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

D = 3
GAIN = np.array([[0.6, 0.2, 0.0], [0.0, 0.5, 0.0], [0.1, 0.0, 0.3]])  # spread, shrunk
BIAS = np.array([0.02, -0.01, 0.05])
COV = np.array([[0.010, 0.004, 0.0], [0.004, 0.008, 0.002], [0.0, 0.002, 0.005]])
RHO = 0.8


def _rollouts(steps: int, robots: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Truths and estimates made by the model itself, with an episode break half way for every robot."""
    truth = rng.normal(0.0, 0.1, (steps, robots, D))
    chol = np.linalg.cholesky(COV)
    r = rng.standard_normal((robots, D)) @ chol.T
    residual = []
    for t in range(steps):
        if t == steps // 2:  # a new episode: an independent residual
            r = rng.standard_normal((robots, D)) @ chol.T
        residual.append(r)
        r = RHO * r + np.sqrt(1 - RHO**2) * rng.standard_normal((robots, D)) @ chol.T
    fresh = np.zeros((steps, robots), dtype=bool)
    fresh[0] = fresh[steps // 2] = True
    return truth, truth @ GAIN.T + BIAS + np.stack(residual), fresh


def test_the_fit_recovers_the_gain_bias_covariance_and_persistence_it_was_made_with():
    truth, estimate, fresh = _rollouts(4000, 8, np.random.default_rng(0))
    model = fit_error_model(truth, estimate, ["gap"] * 8, fresh, ridge=1e-6)
    assert model.types == ("gap",)
    assert np.allclose(model.gain[0], GAIN, atol=0.01)
    assert np.allclose(model.bias[0], BIAS, atol=0.005)
    assert np.allclose(model.chol[0] @ model.chol[0].T, COV, atol=0.0007)
    assert model.rho[0] == pytest.approx(RHO, abs=0.01)
    signal = (truth @ GAIN.T).reshape(-1, D).var(0).sum()
    assert model.fit_r2[0] == pytest.approx(signal / (signal + np.trace(COV)), abs=0.02)


def test_the_types_are_fitted_apart():
    rng = np.random.default_rng(1)
    truth, estimate, fresh = _rollouts(6000, 4, rng)
    estimate[:, 2:] = truth[:, 2:]  # robots 2 and 3 estimate perfectly
    model = fit_error_model(truth, estimate, ["gap", "gap", "flat", "flat"], fresh, ridge=1e-6)
    flat, gap = model.type_index(["flat", "gap"])
    assert np.allclose(model.gain[flat], np.eye(D), atol=1e-6) and np.allclose(model.bias[flat], 0.0, atol=1e-6)
    assert np.allclose(model.gain[gap], GAIN, atol=0.03)


def test_drawn_errors_keep_the_fitted_covariance_and_persistence_and_leave_clean_robots_alone():
    model = ScanErrorModel(
        ("gap",), GAIN[None], BIAS[None], np.array([RHO]), np.linalg.cholesky(COV)[None], np.array([0.5])
    )
    robots = 4000
    errors = FittedScanErrors(model, ["gap"], robots, np.random.default_rng(2))
    errors.reset(np.arange(robots), np.zeros(robots, dtype=int))
    truth = np.random.default_rng(3).normal(0.0, 0.1, (robots, D))
    degraded = np.arange(robots) >= 10
    first = errors.apply(truth, np.zeros(robots, dtype=int), degraded)
    second = errors.apply(truth, np.zeros(robots, dtype=int), degraded)
    assert np.array_equal(first[:10], truth[:10]), "clean robots see the truth"
    r1, r2 = (x[10:] - truth[10:] @ GAIN.T - BIAS for x in (first, second))
    assert np.allclose(np.cov(r1.T), COV, atol=0.0015), "the stationary covariance"
    lag = (r1 * r2).sum() / (r1 * r1).sum()
    assert lag == pytest.approx(RHO, abs=0.03), "one step later the residual keeps rho of itself"


def _model(types=("hurdle", "step"), gain=0.5, bias=0.1) -> ScanErrorModel:
    k, d = len(types), 132
    return ScanErrorModel(
        tuple(types),
        np.broadcast_to(gain * np.eye(d), (k, d, d)).copy(),
        np.full((k, d), bias),
        np.zeros(k),
        np.zeros((k, d, d)),
        np.zeros(k),
        source="test",
    )


def test_the_env_hands_the_actor_the_models_estimate_and_the_critic_the_truth(tmp_path):
    path = tmp_path / "errors.npz"
    _model().save(path)
    env = ParkourEnv(
        4,
        EnvConfig(scan_noise=ScanNoiseConfig(episode_fraction=1.0, model=str(path))),
        RobotConfig(),
        TerrainConfig(types=["hurdle", "step"], num_levels=2),
        SimConfig(nthread=1),
        seed=3,
    )
    env.physics.qpos[:, 0] += 2.0  # obstacles in the grid
    env.state = env._read_state()
    obs = env._observations()
    seen, truth = obs["policy"][:, PROPRIO_DIM:], obs["critic"][:, PROPRIO_DIM : PROPRIO_DIM + 132]
    assert truth.std() > 0.02, "relief in the grid, so the test can fail"
    assert torch.allclose(seen, (0.5 * truth + 0.1).clamp(max=env.env_cfg.observations.scandot_ceiling), atol=1e-5)


def test_a_missing_type_a_missing_file_and_a_corrupt_file_are_refused_by_name(tmp_path):
    path = tmp_path / "errors.npz"
    _model(types=("hurdle",)).save(path)

    def make(model: str) -> ParkourEnv:
        noise = ScanNoiseConfig(episode_fraction=1.0, model=model)
        terrain = TerrainConfig(types=["hurdle", "step"], num_levels=2)
        return ParkourEnv(2, EnvConfig(scan_noise=noise), RobotConfig(), terrain, SimConfig(nthread=1))

    with pytest.raises(ValueError, match="env.scan_noise.model=.*no errors for terrain type.*step"):
        make(str(path))
    with pytest.raises(ValueError, match="scan error model not found"):
        make(str(tmp_path / "none.npz"))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="is not a scan error model"):
        ScanErrorModel.load(bad)
    np.savez(
        bad,
        types=np.array(["hurdle"]),
        gain=np.zeros((1, 3, 3)),
        bias=np.zeros((1, 2)),
        rho=np.zeros(1),
        chol=np.zeros((1, 3, 3)),
        fit_r2=np.zeros(1),
        source=np.array(""),
    )
    with pytest.raises(ValueError, match="gain has shape"):
        ScanErrorModel.load(bad)
