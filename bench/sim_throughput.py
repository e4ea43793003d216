"""VecEnv.step throughput against bare mujoco.batch stepping of the same model, in one run.

For each size, both are timed over the same physics steps, in alternating chunks so that drifting
machine load hits both alike: each bare chunk starts from the env's states at the start of its
chunk and replays the joint targets the env applied. Prints one JSON line per size; the last line holds
all sizes. Usage: python bench/sim_throughput.py [--envs 32 256] [--steps 200] [--terrain mixed]
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco.batch
import torch

from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.world.config import TERRAIN_TYPES, RobotConfig, SimConfig, TerrainConfig


def measure(num_envs: int, steps: int, chunks: int, types: list[str]) -> dict:
    sim = SimConfig()
    env = ParkourEnv(num_envs, EnvConfig(), RobotConfig(), TerrainConfig(types=types), sim, seed=0)
    raw = mujoco.batch.Batch(env.model, num_envs, nthread=sim.nthread)
    raw_qpos, raw_qvel, raw_ctrl = raw.bind("qpos"), raw.bind("qvel"), raw.bind("ctrl")
    gen = torch.Generator().manual_seed(0)
    env_t = raw_t = 0.0
    per_chunk = max(1, steps // chunks)
    for _ in range(chunks):
        # the bare batch replays the env's chunk: same start states, same joint targets
        start = env.physics.qpos.copy(), env.physics.qvel.copy()
        actions = [torch.randn(num_envs, 12, generator=gen) * 0.5 for _ in range(per_chunk)]
        targets = []
        t = time.perf_counter()
        for a in actions:
            env.step(a)
            targets.append(env.physics.ctrl.copy())
        env_t += time.perf_counter() - t
        raw_qpos[:], raw_qvel[:] = start
        raw.forward()
        t = time.perf_counter()
        for tgt in targets:  # the least Python a bare loop can have: one call per policy step
            raw_ctrl[:] = tgt
            raw.step(nstep=sim.decimation)
        raw_t += time.perf_counter() - t
    n = per_chunk * chunks * num_envs
    return {
        "envs": num_envs,
        "env_steps_per_s": round(n / env_t, 1),
        "raw_steps_per_s": round(n / raw_t, 1),
        "ratio": round(raw_t / env_t, 3),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, nargs="+", default=[32, 256])
    p.add_argument("--steps", type=int, default=300, help="policy steps per size")
    p.add_argument("--chunks", type=int, default=6)
    p.add_argument("--terrain", default="mixed", help="a terrain type or 'mixed'")
    args = p.parse_args()
    torch.set_num_threads(1)
    types = list(TERRAIN_TYPES) if args.terrain == "mixed" else [args.terrain]
    results = []
    for n in args.envs:
        r = measure(n, args.steps, args.chunks, types)
        results.append(r)
        print(json.dumps(r), flush=True)
    print(json.dumps({"bench": "sim_throughput", "terrain": args.terrain, "results": results}))


if __name__ == "__main__":
    main()
