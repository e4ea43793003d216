"""One 10 Hz frame of depth plus events against the physics of the 5 policy steps between frames.

For 32 environments on the mixed terrain: the robots walk with random actions (untimed) so that
their views vary, then in alternating rounds we time one sensor frame (ray cast, shading, flow,
event model, depth degradation, for every robot) and the env's own physics calls for one camera
period. Prints one JSON line per event model; the last line holds both.
Usage: python bench/sensor_throughput.py [--envs 32] [--rounds 12] [--lighting normal]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from omegaconf import OmegaConf

from esparkour.config import config_dir
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.sensors.config import EventCameraConfig, LightingConfig, SensorConfig
from esparkour.sensors.suite import SensorSuite
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig


def measure(num_envs: int, rounds: int, model: str, lighting: LightingConfig) -> dict:
    env = ParkourEnv(num_envs, EnvConfig(), RobotConfig(), TerrainConfig(), SimConfig(), seed=0)
    sensors = SensorConfig(depth=True, events=True, event_camera=EventCameraConfig(model=model))
    suite = SensorSuite(sensors, lighting, env.layout, num_envs)
    suite.reset(np.arange(num_envs))
    period = sensors.camera.period_steps
    gen = torch.Generator().manual_seed(0)
    suite.step(env.state)  # compile the kernels
    sense_t = phys_t = 0.0
    for _ in range(rounds):
        for _ in range(period):
            env.step(torch.randn(num_envs, env.num_actions, generator=gen) * 0.3)
        t = time.perf_counter()
        for _ in range(period):  # one camera period of sensing: a frame (and frame_diff's internal renders)
            suite.step(env.state)
        sense_t += time.perf_counter() - t
        targets = env.physics.ctrl.copy()
        t = time.perf_counter()
        for _ in range(period):
            env.physics.step(targets, env.sim_cfg.decimation, env.sim_cfg.exact_motor_energy)
        phys_t += time.perf_counter() - t
    return {
        "envs": num_envs,
        "event_model": model,
        "lighting": lighting.name,
        "frame_ms": round(1e3 * sense_t / rounds, 2),
        "physics_ms": round(1e3 * phys_t / rounds, 2),
        "ratio": round(sense_t / phys_t, 3),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, default=32)
    p.add_argument("--rounds", type=int, default=12)
    p.add_argument("--lighting", default="normal")
    args = p.parse_args()
    torch.set_num_threads(1)
    lighting = LightingConfig(
        **OmegaConf.to_container(OmegaConf.load(config_dir() / "lighting" / f"{args.lighting}.yaml"))
    )
    results = []
    for model in ("linearized", "frame_diff"):
        r = measure(args.envs, args.rounds, model, lighting)
        results.append(r)
        print(json.dumps(r), flush=True)
    print(json.dumps({"bench": "sensor_throughput", "results": results}))


if __name__ == "__main__":
    main()
