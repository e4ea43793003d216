"""Distillation's speed against its parts, timed in one run: phase 0's fresh frames/s and DAgger's env steps/s.

The student is the shipped recipe's (event_snn: cnn SNN encoder, T = 4 time-bin maps, raised-ground answers) on the
distill stage's 32 robots under randomised light, taught by the shipped teacher. Timed bare, per fresh camera frame
(one robot's): the physics of the camera period's 5 policy steps, the sensing of one frame, the teacher's 5 forward
passes, and one encoder update of ``vision_batch`` frames divided by its frames. Phase 0 is then run for ``--frames``
fresh frames, each drawn once (``distill.pretrain_reuse=1``), and its rate compared with the rate its slowest part
allows (``phase0_limit_frames_per_s``): the target is 0.8 of it. For DAgger, one iteration's parts are timed bare (the
env's steps, the teacher's labels, the student's forward and backward through the window, the actor's and the vision
replay's updates) and ``dagger_ratio`` is their sum over a measured iteration: the target is 0.5. Last line JSON.
Usage: python bench/distill_throughput.py [--frames 9600] [--iterations 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from omegaconf import OmegaConf

import esparkour  # noqa: F401  (first: it sets torch's OpenMP wait policy, which torch reads as it loads)
from esparkour.algorithms.distillation import DAgger
from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.algorithms.vision_pretraining import collect_frames
from esparkour.config import compose_stage
from esparkour.envs.factory import make_env
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.student import YAW_SLICE, Student
from esparkour.policies.student_policy import (
    StudentPolicy,
    estimate_errors,
    scandots_in_view,
    student_sensors,
)
from esparkour.stages.common import DEFAULT_TEACHER, use_threads


def timed(call, repeats: int) -> float:
    """Seconds per call, after one untimed call."""
    call()
    started = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - started) / repeats


def build(threads: int, overrides: list[str]):
    cfg = compose_stage(
        "distill",
        [
            "lighting=randomized",
            "student.scan_raised_class=true",
            f"threads={threads}",
            f"sim.nthread={threads}",
            "record.mcap=false",
            "record.rerun=false",
            *overrides,
        ],
    )
    use_threads(threads)
    cfg = student_sensors(cfg)
    env = make_env(cfg)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(DEFAULT_TEACHER, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    student = Student(
        OmegaConf.to_object(cfg.student), OmegaConf.to_object(cfg.neuron), int(cfg.timestep), env.num_actions
    )
    return cfg, env, teacher, student


def phase_0(threads: int, frames: int, repeats: int) -> dict:
    stream_keys = ("pretrain_frames", "pretrain_ring", "pretrain_report_every")
    cfg, env, teacher, student = build(
        threads, ["distill.pretrain_reuse=1", *(f"distill.{k}={frames}" for k in stream_keys)]
    )
    dcfg = OmegaConf.to_object(cfg.distill)
    dagger = DAgger(env, teacher, student, dcfg, int(cfg.seed))
    n, period, clip = env.num_envs, env.sensors.cfg.camera.period_steps, env.robot_cfg.action_clip
    holdout, _ = collect_frames(env, teacher, "events", scandots_in_view(env), dcfg.vision_batch, log=lambda line: None)
    obs = env.get_observations()
    targets = env.physics.ctrl.copy()
    with torch.no_grad():
        physics = (
            timed(
                lambda: [
                    env.physics.step(targets, env.sim_cfg.decimation, env.sim_cfg.exact_motor_energy)
                    for _ in range(period)
                ],
                repeats,
            )
            / n
        )
        sensing = timed(lambda: [env.sensors.step(env.state) for _ in range(period)], repeats) / n
        forward = timed(lambda: [teacher(obs).clamp(-clip, clip) for _ in range(period)], repeats) / n
    stream = dagger.phase_0(holdout)
    for _ in range(max(1, 2 * dcfg.vision_batch // n)):  # frames for the bare update to draw from, 64 draws each
        stream.ring.add(
            obs["events"],
            torch.zeros(n, stream.ring.target.shape[1]),
            torch.zeros(n, dtype=torch.long),
            64.0,
            dagger.generator,
        )
    update = timed(stream.update, max(3, repeats // 2)) / dcfg.vision_batch
    stream = dagger.phase_0(holdout)  # a fresh ring and counters for the measured run
    started = time.perf_counter()
    stream.run(save=lambda: None, milestone=lambda frames: None, log=lambda line: None)
    rate = frames / (time.perf_counter() - started)
    parts = {"physics": physics, "sensing": sensing, "teacher_forward": forward, "encoder_update": update}
    slowest = max(parts, key=parts.get)
    return {
        "phase0_parts_ms_per_frame": {k: round(1e3 * v, 3) for k, v in parts.items()},
        "phase0_slowest_part": slowest,
        "phase0_frames_per_s": round(rate, 1),
        "phase0_limit_frames_per_s": round(1.0 / parts[slowest], 1),
        "phase0_ratio": round(rate * parts[slowest], 3),
        "phase0_frames": frames,
    }


def dagger_parts(threads: int, iterations: int) -> dict:
    cfg, env, teacher, student = build(threads, [])
    dcfg = OmegaConf.to_object(cfg.distill)
    dagger = DAgger(env, teacher, student, dcfg, int(cfg.seed))
    steps = env.num_envs * dcfg.num_steps_per_env
    dagger.step()  # fills the replay buffers the updates draw from
    measured = timed(dagger.step, iterations)
    obs, clip = env.get_observations(), env.robot_cfg.action_clip
    zeros = torch.zeros(env.num_envs, env.num_actions)
    stepping = timed(lambda: [env.step(zeros) for _ in range(dcfg.num_steps_per_env)], iterations)
    with torch.no_grad():
        labels = timed(lambda: [teacher(obs).clamp(-clip, clip) for _ in range(dcfg.num_steps_per_env)], iterations)
    policy = StudentPolicy(student, env, detach_estimates=True)

    def window() -> None:  # the student through one window, a camera frame every period, then its backward
        loss = torch.zeros(())
        truth = obs["policy"]
        for t in range(dcfg.num_steps_per_env):
            policy.fresh = t % env.sensors.cfg.camera.period_steps == 0
            actions = policy(obs)
            errors = estimate_errors(student, policy.state, obs["heading"], truth[:, YAW_SLICE], truth[:, PROPRIO_DIM:])
            loss = loss + actions.pow(2).mean() + errors["yaw_mse"].mean() + errors["scandot_mse"].mean()
        loss.backward()
        policy.state = Student.detach_state(policy.state)

    student_pass = timed(window, iterations)
    actor = timed(dagger._actor_update, iterations) * dcfg.actor_updates
    vision = timed(dagger._vision_update, iterations) * dcfg.vision_updates
    parts = {
        "env_steps": stepping,
        "teacher_labels": labels,
        "student_forward_backward": student_pass,
        "actor_updates": actor,
        "vision_updates": vision,
    }
    limit = steps / sum(parts.values())
    return {
        "dagger_parts_s_per_iteration": {k: round(v, 3) for k, v in parts.items()},
        "dagger_iteration_s": round(measured, 3),
        "dagger_env_steps_per_s": round(steps / measured, 1),
        "dagger_limit_env_steps_per_s": round(limit, 1),
        "dagger_bare_stepping_env_steps_per_s": round(steps / stepping, 1),
        "dagger_ratio": round(steps / measured / limit, 3),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--frames", type=int, default=9600, help="fresh frames of the measured phase 0")
    p.add_argument("--iterations", type=int, default=3, help="DAgger iterations per timing")
    p.add_argument("--repeats", type=int, default=8, help="camera periods per bare timing")
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    result = {
        "bench": "distill_throughput",
        "threads": args.threads,
        **phase_0(args.threads, args.frames, args.repeats),
    }
    print(json.dumps(result), flush=True)
    result.update(dagger_parts(args.threads, args.iterations))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
