"""Which PPO settings learn the most per wall-clock second on this CPU: each trains from scratch on the same budget.

For each setting ENVSxEPOCHSxMINIBATCHES (24 steps per env, the full profile's [512, 256, 128] networks), in
one run: PPO on levels 0-3 of the mixed world (the quick profile's world, robots starting at level 0)
for ``--seconds`` of wall clock, then the deterministic policy (the actor's mean) acts for
``--eval-steps`` steps in a fresh env of 256 robots with the same seed. Reported per setting: training
env steps/s, iterations, the mean terrain level reached, and the evaluation's mean reward per step and
falls per 1000 robot-steps. The settings share the seed, so the ranking measures the settings, not the
world; one budget measures early learning, which is what a budget this short can see.
Last line JSON, ``best`` = the setting with the highest evaluation reward.
Usage: python bench/ppo_settings.py [--seconds 120] [--settings 512x5x4 512x2x4 ...]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from rsl_rl.runners import OnPolicyRunner

from esparkour.algorithms.config import PPOConfig, TeacherConfig
from esparkour.algorithms.teacher import runner_config
from esparkour.envs.config import CurriculumConfig, EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

EVAL_ENVS = 256


def world(num_envs: int, seed: int) -> ParkourEnv:
    return ParkourEnv(
        num_envs,
        EnvConfig(curriculum=CurriculumConfig(max_init_level=0)),
        RobotConfig(),
        TerrainConfig(num_levels=4),
        SimConfig(),
        seed=seed,
    )


def train_and_score(envs: int, epochs: int, minibatches: int, seconds: float, eval_steps: int, seed: int) -> dict:
    torch.manual_seed(seed)
    env = world(envs, seed)
    cfg = TeacherConfig(ppo=PPOConfig(num_learning_epochs=epochs, num_mini_batches=minibatches))
    runner = OnPolicyRunner(env, runner_config(cfg), log_dir=None, device="cpu")
    start, iterations = time.perf_counter(), 0
    runner.learn(1, init_at_random_ep_len=True)
    iterations += 1
    while time.perf_counter() - start < seconds:
        runner.learn(1)
        iterations += 1
    elapsed = time.perf_counter() - start
    level = float(np.mean(env.curriculum.level))
    policy = runner.get_inference_policy()
    test = world(EVAL_ENVS, seed + 1)
    obs, reward_sum, falls = test.get_observations(), 0.0, 0
    with torch.inference_mode():
        for _ in range(eval_steps):
            obs, rewards, _, extras = test.step(policy(obs))
            reward_sum += float(rewards.sum())
            end = extras.get("episode_end")
            if end is not None:
                falls += int(np.sum(end["fall"]))
    steps = iterations * envs * cfg.num_steps_per_env
    return {
        "setting": f"{envs}x{epochs}x{minibatches}",
        "iterations": iterations,
        "env_steps": steps,
        "train_env_steps_per_s": round(steps / elapsed, 1),
        "terrain_level": round(level, 3),
        "eval_reward_per_step": round(reward_sum / (eval_steps * EVAL_ENVS), 5),
        "eval_falls_per_1000_steps": round(1000 * falls / (eval_steps * EVAL_ENVS), 3),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--seconds", type=float, default=120.0)
    p.add_argument("--eval-steps", type=int, default=250)
    p.add_argument("--settings", nargs="+", default=["512x5x4", "512x3x4", "512x2x4", "1024x3x4", "256x5x4"])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(2)
    results = []
    for setting in args.settings:
        try:
            envs, epochs, minibatches = (int(v) for v in setting.split("x"))
        except ValueError:
            raise SystemExit(f"--settings {setting!r}: write ENVSxEPOCHSxMINIBATCHES, e.g. 512x5x4") from None
        results.append(train_and_score(envs, epochs, minibatches, args.seconds, args.eval_steps, args.seed))
        print(json.dumps(results[-1]), flush=True)
    best = max(results, key=lambda r: r["eval_reward_per_step"])
    print(json.dumps({"bench": "ppo_settings", "seconds": args.seconds, "settings": results, "best": best["setting"]}))


if __name__ == "__main__":
    main()
