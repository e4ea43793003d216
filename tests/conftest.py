"""Shared builders for small, fast environments."""

from __future__ import annotations

import pytest

from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig


def make_test_env(
    num_envs: int = 8, types=("flat",), levels: int = 2, seed: int = 0, randomize: bool = True, **env_kw
) -> ParkourEnv:
    env_cfg = EnvConfig(**env_kw)
    if not randomize:
        r = env_cfg.randomization
        r.friction, r.added_mass, r.motor_strength, r.push_interval_s = [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], 0.0
        env_cfg.spawn_xy_noise = env_cfg.spawn_yaw_noise = 0.0
    terrain = TerrainConfig(types=list(types), num_levels=levels)
    return ParkourEnv(num_envs, env_cfg, RobotConfig(), terrain, SimConfig(nthread=1), seed=seed)


@pytest.fixture
def flat_env() -> ParkourEnv:
    """Flat ground, nominal physics, and no stall termination: a robot may stand as long as it likes."""
    from esparkour.envs.config import TerminationConfig

    return make_test_env(randomize=False, termination=TerminationConfig(stall_s=0.0))
