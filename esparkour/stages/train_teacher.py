"""``esparkour train-teacher``: PPO on the parkour env, with checkpoints, resume and training curves."""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from esparkour.algorithms.teacher import TeacherRunner, load_teacher_checkpoint
from esparkour.envs.factory import make_env
from esparkour.recording.recorder import sampled_recording
from esparkour.reports.curves import plot_training_curves
from esparkour.reports.metrics import metrics_json
from esparkour.stages.checks import check_inputs, resumed_checkpoint
from esparkour.stages.common import config_snapshot, run_dir, use_threads


def run(cfg: DictConfig, out: Path | None = None) -> Path:
    """Train; returns the path of the newest checkpoint."""
    check_inputs("train-teacher", cfg)
    teacher = OmegaConf.to_object(cfg.teacher_training)
    use_threads(int(cfg.threads))
    torch.manual_seed(cfg.seed)
    out = out or run_dir()
    out.mkdir(parents=True, exist_ok=True)
    resume_path = resumed_checkpoint(cfg, "train-teacher")
    payload = load_teacher_checkpoint(resume_path) if resume_path is not None else None  # fail before building anything
    env = make_env(cfg)
    runner = TeacherRunner(env, teacher, out, config_snapshot(cfg))
    if resume_path is not None:
        runner.resume_from(resume_path, payload)
        print(
            f"[train-teacher] resumed from {resume_path} at iteration {runner.current_learning_iteration} "
            f"({runner.resumed_state()})",
            flush=True,
        )
    remaining = teacher.iterations - runner.current_learning_iteration
    if remaining <= 0:
        print(
            f"[train-teacher] already trained {runner.current_learning_iteration} of {teacher.iterations} iterations",
            flush=True,
        )
        return resume_path
    print(
        f"[train-teacher] {env.num_envs} envs x {teacher.num_steps_per_env} steps, iterations "
        f"{runner.current_learning_iteration}..{teacher.iterations - 1}, run dir {out}",
        flush=True,
    )
    with sampled_recording(
        cfg, env, out, "train-teacher", teacher.num_steps_per_env, runner.current_learning_iteration
    ):
        runner.learn(remaining, init_at_random_ep_len=resume_path is None)
    metrics_json(out / "metrics.csv")
    plot_training_curves(out / "metrics.csv", out / "training_curves.png")
    print(f"[train-teacher] done: {out / 'latest.pt'}", flush=True)
    return out / "latest.pt"
