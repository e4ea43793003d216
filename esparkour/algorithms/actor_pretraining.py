"""Before distillation, fit the student's actor to the teacher on the teacher's own observations, without a camera.

Why: the actor's input is [proprio with yaw | scandots], the teacher's observation, so it can learn to act before
the student sees anything. Handed the true yaw and scandots (``evaluate.student_oracle=yaw_scandots``), the
actor of the student shipped in sessions 8-10 cleared 44 % of level-3 hurdles where its teacher cleared 97 %: DAgger's 8
actor steps per iteration, on what 32 camera-carrying robots saw, left it far from its teacher. Robots without sensors
step several times faster, so here ``actor_pretrain_envs`` of them run DAgger for the actor alone:

- the actor acts on the true observation, mixed with the teacher as in
  distillation: the teacher's share falls linearly from 1 to 0 over ``actor_pretrain_mixing`` iterations;
- the teacher labels every step, and each (observation, label) is kept for ``actor_pretrain_buffer`` iterations;
- after each rollout the actor takes ``actor_pretrain_updates`` steps of ``actor_pretrain_batch`` samples.

Each iteration logs the success of the episodes that ended in it. Once the teacher's share is 0, that is the
actor's own success on the true observation: what ``evaluate.student_oracle=yaw_scandots`` measures later.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from torch import nn

from esparkour.algorithms.distillation import mix_actions, optimiser_step, teacher_share
from esparkour.algorithms.replay import ReplayBuffer
from esparkour.policies.student import Student


def pretrain_actor(
    env,
    teacher: nn.Module,
    student: Student,
    cfg,
    rng: np.random.Generator,
    generator: torch.Generator,
    on_iteration=None,
    log=print,
) -> dict[str, float]:
    """Run ``cfg.actor_pretrain_iterations`` of actor-only DAgger on ``env`` (a ``DistillConfig``'s keys); calls
    ``on_iteration(row)`` with each iteration's metrics and returns the last iteration's with the totals."""
    n, steps, clip = env.num_envs, cfg.num_steps_per_env, env.robot_cfg.action_clip
    obs = env.get_observations()
    memory = ReplayBuffer(
        cfg.actor_pretrain_buffer * steps * n,
        {"obs": ((int(obs["policy"].shape[1]),), torch.float32), "label": ((env.num_actions,), torch.float32)},
        generator,
    )
    optimizer = torch.optim.Adam(student.actor.parameters(), lr=cfg.learning_rate)
    student.train()
    started, row = time.perf_counter(), {}
    log(f"[distill] actor pretrain: {n} robots without a camera, {cfg.actor_pretrain_iterations} iterations")
    for iteration in range(cfg.actor_pretrain_iterations):
        beta = teacher_share(iteration, 0, cfg.actor_pretrain_mixing)
        teacher_acted = 0
        with torch.no_grad():
            for _ in range(steps):
                inputs = obs["policy"]
                target = teacher(obs).clamp(-clip, clip)
                executed, teacher_acts = mix_actions(rng, beta, target, student.actor_on(inputs))
                memory.add(obs=inputs, label=target)
                teacher_acted += int(teacher_acts.sum())
                obs = env.step(executed)[0]
        loss = 0.0
        for _ in range(cfg.actor_pretrain_updates):
            batch = memory.sample(cfg.actor_pretrain_batch)
            step_loss = torch.mean((student.actor_on(batch["obs"]) - batch["label"]) ** 2)
            optimiser_step(optimizer, step_loss, student.actor.parameters(), cfg.max_grad_norm)
            loss += step_loss.item() / cfg.actor_pretrain_updates
        success = {kind: s["success"] for kind, s in env.drain_episode_stats().items() if s["episodes"]}
        row = {
            "iteration": iteration,
            "env_steps": (iteration + 1) * steps * n,
            "wall_s": round(time.perf_counter() - started, 1),
            "beta": round(beta, 4),
            "teacher_fraction": round(teacher_acted / (steps * n), 4),
            "actor_loss": round(loss, 5),
            **{f"success_{kind}": round(rate, 3) for kind, rate in success.items()},
        }
        if on_iteration is not None:
            on_iteration(row)
        log(
            f"[distill] actor pretrain: it {iteration:>4}  beta {beta:.2f}  actor loss {loss:.4f}  success "
            + " ".join(f"{kind}={rate:.2f}" for kind, rate in success.items())
        )
    return {**row, "robots": n, "seconds": round(time.perf_counter() - started, 1)}
