"""``esparkour distill teacher=PATH``: distill the teacher into a student (warm-up, then DAgger).

Writes ``model_N.pt`` / ``latest.pt`` (student weights, optimiser, iteration, the student, neuron
and sensor configs, random states and each robot's level and track), ``metrics.csv`` / ``.json`` and
``training_curves.png`` to the run directory; ``resume=true`` or ``checkpoint=PATH`` continues a run in the phase its
checkpoint was saved in, with the same optimiser and random states. With
``distill.actor_pretrain_iterations`` > 0 the actor is first fitted to the teacher by DAgger on robots without a
camera (phase A, ``algorithms.actor_pretraining``; ``actor_pretrain.csv`` / ``.json``; ``latest.pt`` every
``distill.save_interval`` of its iterations and at its end), and with
``distill.pretrain_frames`` > 0 the encoder to teacher-driven frames (phase 0, ``algorithms.vision_pretraining``):
its held-out fit goes to ``pretrain.json``. ``pretrained.pt`` is the checkpoint after them, which a resume starts
warm-up from. At the end it also writes ``model.pt``, the file to ship: the last checkpoint without the optimiser (a
third of the size), its weights the mean of those saved over the last ``distill.average_fraction`` of the iterations.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf, open_dict

from esparkour.algorithms.actor_pretraining import pretrain_actor
from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.distillation import DAgger, adam_steps, curriculum_state, restore_curriculum
from esparkour.algorithms.frame_stream import check_state
from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.algorithms.vision_pretraining import collect_frames
from esparkour.algorithms.weight_average import average_checkpoints
from esparkour.envs.factory import make_env
from esparkour.errors import UserError
from esparkour.policies.checkpoint import (
    check_match,
    grow_optimizer_state,
    load_checkpoint,
    load_weights,
    restore_rng_states,
    rng_states,
    save_atomic,
)
from esparkour.policies.config import StudentConfig, memory_overrides
from esparkour.policies.student import (
    HEAD_KEYS,
    KIND,
    RESUME_REQUIRED,
    Student,
    memory_changes,
    new_heads,
    with_legacy_defaults,
)
from esparkour.policies.student_policy import (
    scandots_in_view,
    student_sensors,
    vision_group,
)
from esparkour.recording.recorder import sampled_recording
from esparkour.reports.curves import plot_phase_0_curve, plot_training_curves
from esparkour.reports.metrics import CsvLog, metrics_json
from esparkour.stages.checks import check_inputs, resumed_checkpoint
from esparkour.stages.common import (
    config_snapshot,
    required_teacher,
    run_dir,
    use_threads,
)
from esparkour.versions import versions

COLUMNS = [
    "iteration",
    "env_steps",
    "wall_s",
    "steps_per_s",
    "beta",
    "teacher_fraction",
    "action_loss",
    "yaw_loss",
    "scan_loss",
    "scan_variance",
    "actor_loss",
    "vision_loss",
    "unstable_resets",
]
ACTOR_PRETRAIN_COLUMNS = ["iteration", "env_steps", "wall_s", "beta", "teacher_fraction", "actor_loss"]


def without_sensors(cfg: DictConfig) -> DictConfig:
    """The same config with no camera: phase A's robots, which act on the teacher's observation alone."""
    cfg = cfg.copy()
    with open_dict(cfg):
        cfg.sensors.events = cfg.sensors.depth = False
        cfg.sensors.event_bins = 0
    return cfg


def saved_iterations(dcfg: DistillConfig) -> list[int]:
    """The iterations whose ``model_N.pt`` a run to the end saves: every ``save_interval``, and the last."""
    last = dcfg.iterations - 1
    return sorted(set(range(0, last + 1, dcfg.save_interval)) | {last})


def averaged_sources(dcfg: DistillConfig, out: Path, resume: Path | None, start: int) -> list[Path]:
    """The checkpoints whose mean ``model.pt`` holds: those saved from iteration ``iterations * (1 - average_fraction)``
    on. Those saved before a resumed ``start`` lie beside its checkpoint, and must be there now rather than after the
    run."""
    first = dcfg.iterations - round(dcfg.average_fraction * dcfg.iterations, 6)  # 0.2 of 500: from 400, not 400.0000001
    saved = saved_iterations(dcfg)
    iterations = [i for i in saved if i >= first] or saved[-1:]
    sources = [
        out / f"model_{i}.pt" if i >= start or resume is None else resume.parent / f"model_{i}.pt" for i in iterations
    ]
    missing = [p for i, p in zip(iterations, sources) if i < start and not p.is_file()]
    if missing:
        raise UserError(
            f"distill.average_fraction={dcfg.average_fraction} needs {missing[0]}, saved before the resumed {resume}, "
            "and it is not there; resume from that run's folder or lower distill.average_fraction"
        )
    return sources


def phase_0_state(payload: dict | None) -> dict | None:
    """The streamed phase 0's state in a checkpoint saved during or at the end of it (before warm-up), else None."""
    if payload is None or int(payload["iter"]) >= 0:
        return None
    return payload.get("pretrain_state")


def holdout_frames(cfg: DictConfig, teacher, dcfg: DistillConfig, group: str) -> dict:
    """Phase 0's held-out frames: the teacher driving ``pretrain_holdout`` frames on a terrain of their own."""
    held = cfg.copy()
    with open_dict(held):
        held.terrain.seed = int(dcfg.pretrain_holdout_seed)
    env = make_env(held)
    print(
        f"[distill] phase 0: {dcfg.pretrain_holdout} held-out frames on terrain {dcfg.pretrain_holdout_seed}",
        flush=True,
    )
    data, _ = collect_frames(
        env, teacher, group, scandots_in_view(env), int(dcfg.pretrain_holdout), log=lambda line: None
    )
    return data


def write_curve(rows: list[dict], path: Path) -> None:
    """Phase 0's held-out fits, one row per report (``pretrain.csv``; at least one), rewritten whole and atomically."""
    columns = list(dict.fromkeys(k for row in rows for k in row))
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(path)


def run(cfg: DictConfig, out: Path | None = None) -> Path:
    """Distil; returns the path of the final weights-only student (``model.pt``)."""
    check_inputs("distill", cfg)
    dcfg = OmegaConf.to_object(cfg.distill)
    use_threads(int(cfg.threads))
    torch.manual_seed(cfg.seed)
    teacher_path = required_teacher(cfg)
    resume = resumed_checkpoint(cfg, "distill")
    payload = load_checkpoint(resume, KIND, RESUME_REQUIRED) if resume is not None else None
    cfg = student_sensors(cfg)
    env = make_env(cfg)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(teacher_path, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    student_cfg, neuron = OmegaConf.to_object(cfg.student), OmegaConf.to_object(cfg.neuron)
    try:  # a student or distill key that does not fit is a bad override, not a crash
        student = Student(student_cfg, neuron, int(cfg.timestep), env.num_actions)
        dagger = DAgger(env, teacher, student, dcfg, int(cfg.seed))
    except ValueError as err:
        raise UserError(str(err)) from err
    model_memory = memory_overrides(dcfg.model_memory)
    try:  # refused now, not after training
        StudentConfig(**{**asdict(student_cfg), **model_memory})
    except ValueError as err:
        raise UserError(str(err).replace("student.memory_", "distill.model_memory.memory_")) from err
    # a resume goes on in the phase its checkpoint was saved in: phase A (then phase 0 from its start), phase 0 short of
    # its frames, else DAgger
    actor_state = payload.get("actor_pretrain_state") if payload is not None else None
    streamed = phase_0_state(payload)
    before_phase_0 = payload is None or actor_state is not None
    phase_a = dcfg.actor_pretrain_iterations > 0 and (
        payload is None or (actor_state is not None and actor_state["iteration"] < dcfg.actor_pretrain_iterations)
    )
    phase_0 = dcfg.pretrain_frames > 0 and (
        before_phase_0
        or (streamed is not None and streamed.get("counters", {}).get("frames", 0) < dcfg.pretrain_frames)
    )
    # a state that does not fit (one without counters: as if no frame was made) is refused before the run folder is
    # written to, and before phase 0 drives its held-out frames
    if phase_0 and streamed is not None:
        try:
            check_state(streamed, student_cfg.feature_dim, int(scandots_in_view(env).sum()))
        except ValueError as err:
            raise UserError(f"checkpoint {resume}: {err}") from err
    signature = {"student": asdict(student_cfg), "neuron": asdict(neuron), "timestep": int(cfg.timestep)}
    out = out or run_dir()
    out.mkdir(parents=True, exist_ok=True)
    log = CsvLog(out / "metrics.csv", COLUMNS + [f"{m}_{t}" for m in ("success", "fall") for t in env.type_names])
    env_steps, wall = 0, 0.0
    if payload is not None:
        saved = with_legacy_defaults(payload["infos"], resume)
        changed = memory_changes(saved["student"], signature["student"])  # the memory is geometry: it may change
        grown = new_heads(saved["student"], signature["student"])  # and a head may be added
        allowed = {**{k: now for k, (_, now) in changed.items()}, **{k: True for k in grown}}
        check_match(resume, {**saved, "student": {**saved["student"], **allowed}}, signature)
        if changed:
            print(
                "[distill] the scan memory differs from the checkpoint's: "
                + ", ".join(f"student.{k}={now} (checkpoint: {was})" for k, (was, now) in changed.items()),
                flush=True,
            )
        if grown:
            print(
                "[distill] new heads, which the checkpoint has not: " + ", ".join(f"student.{k}=true" for k in grown),
                flush=True,
            )
        prefixes = tuple(HEAD_KEYS[k] for k in grown)
        load_weights(student, payload["student_state_dict"], resume, "student", prefixes)
        dagger.optimizer.load_state_dict(grow_optimizer_state(payload["optimizer_state_dict"], student, prefixes))
        for group in dagger.optimizer.param_groups:  # the config's rate, not the one the checkpoint was saved with
            group["lr"] = dcfg.learning_rate
        dagger.iteration = int(payload["iter"]) + 1
        if "rng_state" in payload:  # checkpoints before 0.2.0 saved none
            restore_rng_states(payload["rng_state"], dagger.generator, dagger.rng, env)
        saved_curriculum = payload["infos"].get("curriculum") or {}  # older checkpoints saved none
        restore_curriculum(env, saved_curriculum.get("level"), saved_curriculum.get("col"))
        dagger.observe_env()
        env_steps, wall = int(payload["infos"]["env_steps"]), float(payload["infos"]["wall_s"])
        log.copy_from(resume.parent / "metrics.csv", int(payload["iter"]))
        print(
            f"[distill] resumed from {resume} at iteration {dagger.iteration} ({env_steps} env steps, optimizer step "
            f"{adam_steps(dagger.optimizer.state_dict())})",
            flush=True,
        )
    sources = averaged_sources(dcfg, out, resume, dagger.iteration)

    def save(name: str, env_steps: int, wall: float, extra: dict | None = None) -> dict:
        state = {
            "student_state_dict": student.state_dict(),
            "optimizer_state_dict": dagger.optimizer.state_dict(),
            "iter": dagger.iteration - 1,
            "infos": {
                "kind": KIND,
                **signature,
                "teacher": str(teacher_path),
                "env_steps": env_steps,
                "wall_s": wall,
                "config": config_snapshot(cfg),
                "versions": versions(),
                "curriculum": curriculum_state(env),
            },
            "rng_state": rng_states(dagger.generator, dagger.rng, env),
            **(extra or {}),
        }
        save_atomic(state, out / name)
        if name != "latest.pt":
            save_atomic(state, out / "latest.pt")
        return state

    if phase_a:
        env_steps, wall = _phase_a(cfg, dcfg, dagger, teacher, actor_state, save, out, resume)
    if phase_0:
        env_steps, wall = _phase_0(cfg, dcfg, dagger, teacher, streamed, save, out, env_steps, wall)
    elif phase_a or actor_state is not None:
        save("pretrained.pt", env_steps, wall)
    print(
        f"[distill] {student_cfg.name} ({student_cfg.encoder}, {neuron.kind if student_cfg.spiking else 'ANN'}, "
        f"T={cfg.timestep}) "
        f"from {teacher_path}: {env.num_envs} envs x {dcfg.num_steps_per_env} steps, iterations "
        f"{dagger.iteration}..{dcfg.iterations - 1}",
        flush=True,
    )
    with sampled_recording(cfg, env, out, "distill", dcfg.num_steps_per_env, dagger.iteration):
        final = _loop(dagger, dcfg, env, log, save, env_steps, wall)
    if len(sources) > 1:
        final = average_checkpoints(sources)
        print(
            f"[distill] model.pt: the mean of the last {len(sources)} checkpoints, {sources[0]} to {sources[-1]}",
            flush=True,
        )
    if model_memory:
        final["infos"]["student"] = {**final["infos"]["student"], **model_memory}
        print(f"[distill] model.pt reads its scan memory with {model_memory} (distill.model_memory)", flush=True)
    save_atomic({k: v for k, v in final.items() if k != "optimizer_state_dict"}, out / "model.pt")
    metrics_json(out / "metrics.csv")
    plot_training_curves(out / "metrics.csv", out / "training_curves.png")
    print(f"[distill] done: {out / 'model.pt'}", flush=True)
    return out / "model.pt"


def _phase_a(
    cfg: DictConfig,
    dcfg: DistillConfig,
    dagger: DAgger,
    teacher,
    state: dict | None,
    save,
    out: Path,
    resume: Path | None,
) -> tuple[int, float]:
    """Run phase A, or continue it from a checkpoint's ``state``, saving ``latest.pt`` every ``save_interval``
    iterations and at its end; returns the run's env steps and wall time after it (phase A comes first: its own)."""
    actor_log = CsvLog(
        out / "actor_pretrain.csv", ACTOR_PRETRAIN_COLUMNS + [f"success_{t}" for t in dagger.env.type_names]
    )
    if state is not None and resume is not None:
        actor_log.copy_from(resume.parent / "actor_pretrain.csv", int(state["iteration"]) - 1)
    result = pretrain_actor(
        make_env(without_sensors(cfg), dcfg.actor_pretrain_envs),
        teacher,
        dagger.student,
        dcfg,
        dagger.rng,
        dagger.generator,
        lambda row: actor_log.append([row]),
        state=state,
        save=lambda progress: save(
            "latest.pt", progress["env_steps"], progress["seconds"], extra={"actor_pretrain_state": progress}
        ),
    )
    (out / "actor_pretrain.json").write_text(json.dumps(result, indent=1))
    return result["env_steps"], result["seconds"]


def _phase_0(
    cfg: DictConfig,
    dcfg: DistillConfig,
    dagger: DAgger,
    teacher,
    streamed: dict | None,
    save,
    out: Path,
    env_steps: int,
    wall: float,
) -> tuple[int, float]:
    """Run (or continue) the streamed phase 0, saving ``latest.pt`` as it goes, ``pretrained_<frames>.pt`` at its
    milestones and ``pretrained.pt`` at its end; returns the run's env steps and wall time after it."""
    stream = dagger.phase_0(holdout_frames(cfg, teacher, dcfg, vision_group(dagger.student)))
    if streamed is not None:
        stream.load_state_dict(streamed)
    before = stream.counters.env_steps, stream.counters.seconds

    def totals() -> tuple[int, float]:
        return env_steps + stream.counters.env_steps - before[0], wall + stream.counters.seconds - before[1]

    plotted = 0  # the curve's rows already drawn: plotting takes 0.5 s, so a save with no new fit draws nothing

    def keep(name: str) -> None:
        nonlocal plotted
        save(name, *totals(), extra={"pretrain_state": stream.state_dict()})
        if len(stream.counters.rows) > plotted:  # a save may come before the first held-out fit: no curve yet
            write_curve(stream.counters.rows, out / "pretrain.csv")
            plot_phase_0_curve(out / "pretrain.csv", out / "pretrain_curve.png", list(dagger.env.type_names))
            plotted = len(stream.counters.rows)

    result = stream.run(lambda: keep("latest.pt"), lambda frames: keep(f"pretrained_{frames}.pt"))
    (out / "pretrain.json").write_text(json.dumps(result, indent=1))
    keep("pretrained.pt")
    dagger.observe_env()
    return totals()


def _loop(dagger: DAgger, dcfg, env, log: CsvLog, save, env_steps: int, wall: float) -> dict:
    """Iterate to the end, logging each iteration and saving every ``save_interval``; returns the last save."""
    while dagger.iteration < dcfg.iterations:
        t = time.perf_counter()
        m = dagger.step()
        seconds = time.perf_counter() - t
        steps = env.num_envs * dcfg.num_steps_per_env
        env_steps, wall = env_steps + steps, wall + seconds
        stats = env.drain_episode_stats()
        row = {
            "iteration": dagger.iteration - 1,
            "env_steps": env_steps,
            "wall_s": round(wall, 2),
            "steps_per_s": round(steps / seconds, 1),
            **{k: round(v, 5) for k, v in m.items()},
            **{
                f"{k}_{kind}": round(s[k], 3) for kind, s in stats.items() for k in ("success", "fall") if s["episodes"]
            },
            "unstable_resets": sum(s["unstable_resets"] for s in stats.values()),
        }
        log.append([row])
        print(
            f"[distill] it {row['iteration']:>5}  steps {env_steps:>9}  {row['steps_per_s']:>6.0f} steps/s  beta "
            f"{m['beta']:.2f}  "
            f"action loss {m['action_loss']:.4f}  yaw loss {m['yaw_loss']:.4f}  scan loss {m['scan_loss']:.4f} (var "
            f"{m['scan_variance']:.4f})  "
            f"actor loss {m['actor_loss']:.4f}  vision loss {m['vision_loss']:.4f}",
            flush=True,
        )
        if (dagger.iteration - 1) % dcfg.save_interval == 0:
            save(f"model_{dagger.iteration - 1}.pt", env_steps, wall)
    return save(f"model_{dagger.iteration - 1}.pt", env_steps, wall)
