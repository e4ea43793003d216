"""``esparkour evaluate``: one episode per robot at a fixed level and speed, per terrain type, no curriculum.

Runs on ``evaluate.terrain_seed``, a terrain the teacher never trained on, and writes
``results.json`` (plus ``results.md`` and ``results.csv``) to the run directory: per terrain type, the success rate
with its binomial standard error. What it prints also goes to the run's ``cli.log``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from esparkour.algorithms.teacher import load_teacher_checkpoint, load_teacher_policy, policy_actions
from esparkour.envs.factory import evaluation_config, make_env
from esparkour.errors import UserError
from esparkour.policies.student import load_student
from esparkour.policies.student_policy import (
    ESTIMATE_ERRORS,
    StudentPolicy,
    as_distilled,
)
from esparkour.recording.progress import Progress
from esparkour.recording.recorder import RolloutRecorder, is_recording
from esparkour.reports.metrics import binomial_standard_error
from esparkour.reports.tables import write_results
from esparkour.stages.checks import check_inputs, evaluated_checkpoint
from esparkour.stages.common import log_line, required_teacher, run_dir, use_threads
from esparkour.versions import versions


def camera_differences(payload: dict, camera: DictConfig) -> list[str]:
    """The ``sensors.camera`` keys this run sets apart from the camera a student was distilled with, as ``key=now
    (distilled: then)``. Why: the run's config, not the checkpoint, builds the camera, and where it points decides what
    a student can see (the shipped student on level-3 hurdles: 3 % at a 20 deg pitch, 56 % at 30 deg; session 28), so
    an evaluation on another camera is a robustness test, to be run on purpose. Checkpoints without a recorded config
    give nothing to compare."""
    saved = payload["infos"].get("config", {}).get("sensors", {}).get("camera")
    if saved is None:
        return []
    now = OmegaConf.to_container(camera, resolve=True)
    return [f"sensors.camera.{k}={now[k]} (distilled: {v})" for k, v in saved.items() if k in now and now[k] != v]


# episodes a type below which a success rate's standard error (up to 0.5 / sqrt(n)) passes 9 percentage points
FEW_EPISODES = 32


def few_episodes_warning(episodes: int) -> str | None:
    """The warning for fewer than ``FEW_EPISODES`` episodes a terrain type, whose figures are too noisy to compare
    policies by; None from there up."""
    if episodes >= FEW_EPISODES:
        return None
    worst, enough = binomial_standard_error(0.5, episodes), binomial_standard_error(0.5, FEW_EPISODES)
    return (
        f"[evaluate] warning: {episodes} episode{'s' if episodes > 1 else ''} a terrain type: a success rate's "
        f"standard error reaches {100 * worst:.0f} percentage points, so these figures are noisy; "
        f"evaluate.episodes={FEW_EPISODES} or more keep it under {100 * enough:.0f}"
    )


def run_episodes(env, policy, max_steps: int, log: Callable[[str], None] = print) -> dict[str, np.ndarray]:
    """Step until every robot has finished its first episode; returns each robot's outcome. Progress lines give the
    time so far and an estimate of what is left (an upper bound: every episode has ended by ``max_steps``)."""
    outcome: dict[str, np.ndarray] = {}
    recorded = np.zeros(env.num_envs, dtype=bool)
    obs = env.get_observations()
    progress = Progress("[evaluate] step", max_steps, log)
    with torch.no_grad():
        for step in range(max_steps + 1):
            progress.update(step, f"{int(recorded.sum())} of {env.num_envs} episodes finished")
            obs, _, _, extras = env.step(policy(obs))
            end = extras.get("episode_end")
            if end is not None:
                fresh = ~recorded[end["ids"]]
                for k, v in end.items():
                    outcome.setdefault(k, np.empty(env.num_envs, dtype=np.asarray(v).dtype))[end["ids"][fresh]] = (
                        np.asarray(v)[fresh]
                    )
                recorded[end["ids"][fresh]] = True
            if recorded.all():
                break
    if not recorded.all():
        raise RuntimeError("some episodes did not end within the episode length")
    elapsed = time.perf_counter() - progress.started
    log(f"[evaluate] all {env.num_envs} episodes finished after {step + 1} steps in {elapsed:.0f} s")
    return outcome


def summarise(outcome: dict[str, np.ndarray]) -> dict[str, dict]:
    table = {}
    for kind in sorted(set(outcome["type"].tolist())):
        m = outcome["type"] == kind
        dist, energy = outcome["distance_m"][m], outcome["motor_energy_j"][m]
        episodes, success = int(m.sum()), float(outcome["success"][m].mean())
        table[kind] = {
            "episodes": episodes,
            "success_rate": success,
            "success_rate_se": binomial_standard_error(success, episodes),
            "goals_reached": float(outcome["goals_reached"][m].mean()),
            "distance_m": float(dist.mean()),
            "falls": int(outcome["fall"][m].sum()),
            "unstable_resets": int(outcome["unstable"][m].sum()),  # falls the physics blew up in, its robot reset
            "time_outs": int(outcome["time_out"][m].sum()),
            "motor_energy_j": float(energy.mean()),
            # per metre over the episodes that went somewhere, so a robot that falls at once saves nothing
            "motor_energy_j_per_m": float(energy[dist > 0.5].sum() / dist[dist > 0.5].sum())
            if (dist > 0.5).any()
            else float("nan"),
            # students: how far their yaw and scandot estimates were from the truth, per step, over the episode
            **{key: float(outcome[key][m].mean()) for key in ESTIMATE_ERRORS if key in outcome},
        }
    return table


def teacher_actor(checkpoint: Path, obs_dims: dict[str, int], num_actions: int):
    """The teacher's actor as a function of [proprio with yaw | scandots], the student's actor's input."""
    actor, _ = load_teacher_policy(checkpoint, obs_dims, num_actions)
    return lambda policy_obs: policy_actions(actor, policy_obs)


def run(cfg: DictConfig, out: Path | None = None) -> dict:
    """Evaluate; returns the results (also written as results.json / .md / .csv)."""
    check_inputs("evaluate", cfg)
    use_threads(int(cfg.threads))
    ev = OmegaConf.to_object(cfg.evaluate)
    checkpoint = evaluated_checkpoint(cfg)
    teacher = required_teacher(cfg) if ev.student_actor == "teacher" else None
    memory = ev.memory_overrides()
    student = payload = None
    if ev.policy == "student":
        try:
            student, payload = load_student(checkpoint, memory=memory)
        except ValueError as err:  # a memory key out of its range
            raise UserError(f"evaluate.student_memory: {err}") from err
        cfg = as_distilled(cfg, payload)
        differences = camera_differences(payload, cfg.sensors.camera)
        if differences:
            log_line(f"[evaluate] note: {checkpoint} was distilled with another camera: {', '.join(differences)}")
    else:
        load_teacher_checkpoint(checkpoint)  # a damaged file is refused before the world is built
    cfg = evaluation_config(cfg)
    num_types = len(cfg.terrain.types)
    env = make_env(cfg, num_envs=ev.episodes * num_types)
    obs_dims = {k: int(v.shape[1]) for k, v in env.get_observations().items()}
    if student is None:
        policy, _ = load_teacher_policy(checkpoint, obs_dims, env.num_actions)
        name = "teacher"
    else:
        actor = teacher_actor(teacher, obs_dims, env.num_actions) if ev.student_actor == "teacher" else None
        try:
            policy = StudentPolicy(student, env, str(ev.student_oracle), track_errors=True, actor=actor)
        except ValueError as err:
            raise UserError(str(err)) from err
        env.step_hooks.append(policy.after_step)
        name = student.cfg.name if ev.student_oracle == "none" else f"{student.cfg.name}+oracle_{ev.student_oracle}"
        name += "+teacher_actor" if actor is not None else ""
    log_line(
        f"[evaluate] {name} {checkpoint}: level {ev.level}, {ev.episodes} episodes x {num_types} terrain types "
        f"on {cfg.terrain.columns_per_type} tracks each at "
        f"{ev.speed * cfg.lighting.speed_scale} m/s, lighting {cfg.lighting.name}"
    )
    warning = few_episodes_warning(int(ev.episodes))
    if warning:
        log_line(warning)
    out = out or run_dir()
    out.mkdir(parents=True, exist_ok=True)
    recorder = None
    if is_recording(cfg.record):  # each robot's first episode, the one scored
        recorder = RolloutRecorder(
            OmegaConf.to_object(cfg.record), env, out, OmegaConf.to_yaml(cfg), f"evaluate-{out.name}", episodes=1
        )
        env.step_hooks.append(recorder)
    try:
        with torch.no_grad():
            outcome = run_episodes(env, policy, env.max_episode_length, log_line)
    finally:
        if recorder is not None:
            recorder.close()
    results = {
        "policy": name,
        "checkpoint": str(checkpoint),
        "level": int(ev.level),
        "lighting": str(cfg.lighting.name),
        "seed": int(cfg.seed),
        "terrain_seed": int(ev.terrain_seed),
        "layouts": int(cfg.terrain.columns_per_type),
        "speed": float(ev.speed * cfg.lighting.speed_scale),
        "camera_pitch_deg": float(cfg.sensors.camera.pitch_deg),
        **({"student_memory": memory} if memory else {}),
        "versions": versions(),  # the physics and libraries behind the figures
        "terrains": summarise(outcome),
    }
    blown_up = sum(t["unstable_resets"] for t in results["terrains"].values())
    if blown_up:
        log_line(f"[evaluate] warning: the physics blew up in {blown_up} episodes, scored as falls (robots reset)")
    write_results(out, results)
    log_line((out / "results.md").read_text())
    if warning:
        log_line(warning)
    log_line(f"[evaluate] results: {out / 'results.json'}, {out / 'results.md'}, {out / 'results.csv'}")
    if recorder is not None:
        log_line("[evaluate] recordings: " + ", ".join(str(p) for p in recorder.paths))
    return results
