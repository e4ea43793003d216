"""What recording costs evaluate: the same episodes with and without the default recorders, in one run.

Builds evaluate's env (default: 32 episodes x 5 terrain types, level 3, 1 m/s) twice with the same
seed, runs one rollout of ``--steps`` steps with a fixed policy (zeros plus noise: the cost of
recording does not depend on what the policy does) bare and with evaluate's default recording (one
robot per terrain type, MCAP and Rerun), alternating. Last line JSON with ``ratio`` =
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

from esparkour.envs.curriculum import CurriculumConfig
from esparkour.envs.goals import CommandConfig
from esparkour.envs.parkour_env import EnvConfig, ParkourEnv
from esparkour.recording.recorder import RecordConfig, RolloutRecorder
from esparkour.sensors.suite import SensorConfig
from esparkour.world.physics import SimConfig
from esparkour.world.robot import RobotConfig
from esparkour.world.terrain import TerrainConfig


def rollout(num_envs: int, steps: int, sensors: bool, record_dir: Path | None) -> float:
    env = ParkourEnv(num_envs, EnvConfig(curriculum=CurriculumConfig(fixed_level=3), commands=CommandConfig(fixed_speed=1.0)),
                     RobotConfig(), TerrainConfig(seed=1000), SimConfig(), seed=0, sensors=SensorConfig(depth=sensors, events=sensors))
    recorder = None
    if record_dir is not None:
        recorder = RolloutRecorder(RecordConfig(mcap=True, rerun=True, robots=5), env, record_dir, "bench: true\n", "bench")
        env.step_hooks.append(recorder)
    gen = torch.Generator().manual_seed(0)
    actions = [torch.randn(num_envs, 12, generator=gen) * 0.2 for _ in range(steps)]
    t = time.perf_counter()
    for a in actions:
        env.step(a)
    if recorder is not None:
        recorder.close()
    return time.perf_counter() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--sensors", action="store_true", help="also record depth and event frames")
    args = p.parse_args()
    torch.set_num_threads(1)
    n = args.episodes * 5
    bare = recorded = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            bare += rollout(n, args.steps, args.sensors, None)
            recorded += rollout(n, args.steps, args.sensors, Path(tmp) / str(k))
    print(json.dumps({"bench": "recording_overhead", "envs": n, "steps": args.steps, "sensors": args.sensors,
                      "bare_s": round(bare / args.rounds, 3), "recording_s": round(recorded / args.rounds, 3),
                      "ratio": round(recorded / bare - 1, 4)}))


if __name__ == "__main__":
    main()
