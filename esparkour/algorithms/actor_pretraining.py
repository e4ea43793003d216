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

Why checkpoints (every ``save_interval`` iterations): phase A takes about 9 minutes on one core, and a run killed in
it used to start over. The replay memory is not kept (40 iterations of 256 robots' samples take 190 MB): a resumed
phase A refills it, so its first updates draw from fewer iterations than an uninterrupted run's.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from torch import nn

from esparkour.algorithms.distillation import (
    adam_steps,
    curriculum_state,
    mix_actions,
    optimiser_step,
    restore_curriculum,
    teacher_share,
)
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
    state: dict | None = None,
    save=None,
) -> dict[str, float]:
    """Run ``cfg.actor_pretrain_iterations`` of actor-only DAgger on ``env`` (a ``DistillConfig``'s keys); calls
    ``on_iteration(row)`` with each iteration's metrics and returns the last iteration's with the totals.

    ``save(state)`` gets, every ``cfg.save_interval`` iterations and after the last, what a killed run needs to go on:
    the iterations done, the optimiser, the env's random state and curriculum, and the totals; ``state`` (one of those)
    continues from there. ``rng`` and ``generator`` are the caller's to save and restore."""
    n, steps, clip = env.num_envs, cfg.num_steps_per_env, env.robot_cfg.action_clip
    optimizer = torch.optim.Adam(student.actor.parameters(), lr=cfg.learning_rate)
    done, before, row = 0, 0.0, {}
    if state is not None:
        optimizer.load_state_dict(state["optimizer"])
        env.rng.bit_generator.state = state["env_rng"]
        restore_curriculum(env, state["curriculum"]["level"], state["curriculum"]["col"])
        done, before, row = int(state["iteration"]), float(state["seconds"]), dict(state["row"])
        log(
            f"[distill] actor pretrain: resumed at iteration {done} of {cfg.actor_pretrain_iterations} (optimizer step "
            f"{adam_steps(optimizer.state_dict())})"
        )
    obs = env.get_observations()
    memory = ReplayBuffer(
        cfg.actor_pretrain_buffer * steps * n,
        {"obs": ((int(obs["policy"].shape[1]),), torch.float32), "label": ((env.num_actions,), torch.float32)},
        generator,
    )
    student.train()
    started = time.perf_counter()

    def seconds() -> float:
        return round(before + time.perf_counter() - started, 1)

    def progress(iterations: int) -> dict:
        return {
            "iteration": iterations,
            "optimizer": optimizer.state_dict(),
            "env_rng": env.rng.bit_generator.state,
            "curriculum": curriculum_state(env),
            "env_steps": iterations * steps * n,
            "seconds": seconds(),
            "row": row,
        }

    log(f"[distill] actor pretrain: {n} robots without a camera, {cfg.actor_pretrain_iterations} iterations")
    for iteration in range(done, cfg.actor_pretrain_iterations):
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
            "wall_s": seconds(),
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
        last = iteration + 1 == cfg.actor_pretrain_iterations
        if save is not None and ((iteration + 1) % cfg.save_interval == 0 or last):
            save(progress(iteration + 1))
    return {**row, "robots": n, "seconds": seconds()}
