"""Where a teacher training iteration's time goes: bare env stepping + bare PPO update vs a real iteration.

In one run, for the configured envs x steps: (a) VecEnv.step with random actions for one
iteration's steps, (b) PPO.update on a full rollout buffer, (c) real OnPolicyRunner.learn
iterations (policy inference, storage, returns, update; logging off). Repeated in alternating
rounds; the last line is JSON with ``ratio`` = (a + b) / c (1.0 means no glue cost) and the
training env steps/s. Usage: python bench/train_throughput.py [--envs 512] [--steps 24] [--epochs 5]
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from rsl_rl.runners import OnPolicyRunner

from esparkour.algorithms.config import PPOConfig, TeacherConfig
from esparkour.algorithms.teacher import runner_config
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, default=512)
    p.add_argument("--steps", type=int, default=24)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--hidden", type=int, nargs="+", default=[512, 256, 128])
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    torch.set_num_threads(2)
    cfg = TeacherConfig(
        num_steps_per_env=args.steps,
        actor_hidden=args.hidden,
        critic_hidden=args.hidden,
        ppo=PPOConfig(num_learning_epochs=args.epochs, num_mini_batches=args.minibatches),
    )
    env = ParkourEnv(args.envs, EnvConfig(), RobotConfig(), TerrainConfig(), SimConfig(), seed=0)
    runner = OnPolicyRunner(env, runner_config(cfg), log_dir=None, device="cpu")
    runner.learn(1)  # warm up (allocations, first update)
    gen = torch.Generator().manual_seed(0)
    step_t = update_t = iter_t = 0.0
    for _ in range(args.rounds):
        actions = [torch.randn(args.envs, env.num_actions, generator=gen) * 0.5 for _ in range(args.steps)]
        t = time.perf_counter()
        with torch.inference_mode():
            for a in actions:
                env.step(a)
        step_t += time.perf_counter() - t
        # a full buffer for the bare update (untimed collection)
        obs = env.get_observations()
        with torch.inference_mode():
            for _ in range(args.steps):
                obs, rew, done, extras = env.step(runner.alg.act(obs))
                runner.alg.process_env_step(obs, rew, done, extras)
            runner.alg.compute_returns(obs)
        t = time.perf_counter()
        runner.alg.update()
        update_t += time.perf_counter() - t
        t = time.perf_counter()
        runner.learn(1)
        iter_t += time.perf_counter() - t
    n = args.rounds
    samples = args.envs * args.steps
    result = {
        "envs": args.envs,
        "steps_per_env": args.steps,
        "epochs": args.epochs,
        "minibatches": args.minibatches,
        "bare_step_s": round(step_t / n, 3),
        "bare_update_s": round(update_t / n, 3),
        "iteration_s": round(iter_t / n, 3),
        "update_us_per_sample": round(1e6 * update_t / n / samples, 1),
        "step_us_per_sample": round(1e6 * step_t / n / samples, 1),
        "train_env_steps_per_s": round(samples / (iter_t / n), 1),
        "ratio": round((step_t + update_t) / iter_t, 3),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
