"""What recording costs evaluate: the same episodes with and without the default recorders, in one run.

Builds evaluate's env (default: 32 episodes x 5 terrain types, level 3, 1 m/s) and steps it with a
fixed policy (zeros plus noise: the cost of recording does not depend on what the policy does) in
alternating chunks without and with evaluate's default recording (one robot per terrain type, MCAP
and Rerun, as conf/evaluate.yaml sets it), so drifting machine load hits both alike. Last line JSON with ``ratio`` =
recording time / bare time - 1 (target <= 0.10).
Usage: python bench/recording_overhead.py [--episodes 32] [--steps 200] [--sensors]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch
from omegaconf import OmegaConf

from esparkour.config import config_dir
from esparkour.envs.config import CommandConfig, CurriculumConfig, EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.recording.config import RecordConfig
from esparkour.recording.recorder import RolloutRecorder
from esparkour.sensors.config import SensorConfig
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig


def measure(num_envs: int, steps: int, rounds: int, sensors: bool, record_dir: Path) -> tuple[float, float]:
    """Alternate chunks of ``steps`` steps without and with the recorder on one env; total times of each."""
    env = ParkourEnv(
        num_envs,
        EnvConfig(curriculum=CurriculumConfig(fixed_level=3), commands=CommandConfig(fixed_speed=1.0)),
        RobotConfig(),
        TerrainConfig(seed=1000),
        SimConfig(),
        seed=0,
        sensors=SensorConfig(depth=sensors, events=sensors),
    )
    record = OmegaConf.to_object(
        OmegaConf.merge(OmegaConf.structured(RecordConfig), OmegaConf.load(config_dir() / "evaluate.yaml").record)
    )
    recorder = RolloutRecorder(record, env, record_dir, "bench: true\n", "bench")
    gen = torch.Generator().manual_seed(0)
    bare = recorded = 0.0
    for _ in range(rounds):
        for with_recorder in (False, True):
            actions = [torch.randn(num_envs, 12, generator=gen) * 0.2 for _ in range(steps)]
            env.step_hooks = [recorder] if with_recorder else []
            t = time.perf_counter()
            for a in actions:
                env.step(a)
            elapsed = time.perf_counter() - t
            if with_recorder:
                recorded += elapsed
            else:
                bare += elapsed
    t = time.perf_counter()
    recorder.close()
    return bare, recorded + time.perf_counter() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--steps", type=int, default=50, help="steps per chunk")
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--sensors", action="store_true", help="also record depth and event frames")
    args = p.parse_args()
    torch.set_num_threads(1)
    n = args.episodes * 5
    with tempfile.TemporaryDirectory() as tmp:
        bare, recorded = measure(n, args.steps, args.rounds, args.sensors, Path(tmp))
    print(
        json.dumps(
            {
                "bench": "recording_overhead",
                "envs": n,
                "steps": args.steps,
                "sensors": args.sensors,
                "bare_s": round(bare, 3),
                "recording_s": round(recorded, 3),
                "ratio": round(recorded / bare - 1, 4),
            }
        )
    )


if __name__ == "__main__":
    main()
