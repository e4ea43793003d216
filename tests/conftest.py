"""Shared builders for small, fast environments."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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


def tiny_teacher(tmp_path: Path) -> Path:
    """A real (one-iteration, 16-unit) teacher checkpoint written by the project's runner."""
    from esparkour.algorithms.config import TeacherConfig
    from esparkour.algorithms.teacher import TeacherRunner

    runner = TeacherRunner(
        make_test_env(num_envs=2),
        TeacherConfig(num_steps_per_env=2, actor_hidden=[16], critic_hidden=[16], save_interval=1),
        tmp_path / "teacher",
        {},
    )
    runner.learn(1)
    return tmp_path / "teacher" / "latest.pt"


TINY_DISTILL = {
    "num_envs": "2",
    "distill.num_steps_per_env": "5",
    "student.hidden": "32",
    "student.actor_hidden": "[32]",
    "distill.vision_batch": "8",  # the full profile's 64 frames take a quarter second a vision step
    "record.mcap": "false",
    "record.rerun": "false",
}


def tiny_distill(teacher: Path, *overrides: str) -> list[str]:
    """The command line of a distill of a tiny student in seconds (2 robots, 5 steps an iteration, 32 units, no
    recordings); ``overrides`` add keys or replace these."""
    keys = {"teacher": str(teacher), **TINY_DISTILL}
    keys.update(override.split("=", 1) for override in overrides)
    return [sys.executable, "-m", "esparkour.cli", "distill", *(f"{k}={v}" for k, v in keys.items())]


def run_command(command: list[str], timeout: float = 300) -> subprocess.CompletedProcess:
    """Run a command line as a user would, capturing its output as text."""
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def flat_env() -> ParkourEnv:
    """Flat ground, nominal physics, and no stall termination: a robot may stand as long as it likes."""
    from esparkour.envs.config import TerminationConfig

    return make_test_env(randomize=False, termination=TerminationConfig(stall_s=0.0))


@pytest.fixture(scope="module")
def threads_kept():
    """The stages cap torch's and numba's threads for the whole process: give the tests after a module's theirs back
    (a module that runs stages in-process marks itself ``pytest.mark.usefixtures("threads_kept")``)."""
    import numba
    import torch

    threads = torch.get_num_threads(), numba.get_num_threads()
    yield
    torch.set_num_threads(threads[0])
    numba.set_num_threads(threads[1])
