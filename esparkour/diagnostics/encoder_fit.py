"""Which encoder reads the scandots best from one camera frame: ``python -m esparkour.diagnostics.encoder_fit``.

The student's estimate of the scandots in view limits it most (``scan_rows``), and a full distillation takes an
hour or more per variant. This runs phase 0 alone (``algorithms.vision_pretraining``) for several students side
by side: the teacher drives once per sensor setup, and each variant's encoder and a linear probe are fitted to
the same frames and scored on the same held-out frames, the latest in time. Variants are Hydra overrides of the
distill config, each given as ``NAME=OVERRIDE[,OVERRIDE...]`` (``snn=`` is the config as it stands); the overrides
after the options apply to every variant.

    python -m esparkour.diagnostics.encoder_fit --frames 12000 --epochs 3 --variant snn= \
        --variant ann=student=event_ann --variant wide=student.feature_dim=128 [lighting=randomized]

Each variant's ``distill.scan_raised_weight`` weighs its fit's loss as in distill, and the held-out fit is also
reported per terrain type. Writes ``encoder_fit.md`` and ``encoder_fit.json`` to ``--out``;
the last line printed is the JSON.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
from omegaconf import OmegaConf

from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.algorithms.vision_pretraining import (
    PRETRAIN_HOLDOUT,
    collect_frames,
    mirror_permutation,
    pretrain_encoder,
)
from esparkour.config import compose_stage
from esparkour.diagnostics.probe import (
    markdown_table,
    pin_threads,
    probe_parser,
    write_report,
)
from esparkour.envs.factory import make_env
from esparkour.errors import UserError
from esparkour.policies.student import Student
from esparkour.policies.student_policy import scandots_in_view, student_sensors
from esparkour.stages.common import DEFAULT_TEACHER


def parse_variant(text: str) -> tuple[str, list[str]]:
    """``NAME=A,B`` -> (NAME, [A, B]); ``NAME=`` -> (NAME, [])."""
    name, sep, rest = text.partition("=")
    overrides = [o for o in rest.split(",") if o]
    if not sep or not name or any("=" not in o for o in overrides):
        raise UserError(f"--variant {text!r}: write NAME=OVERRIDE[,OVERRIDE...], e.g. ann=student=event_ann")
    return name, overrides


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__, overrides="Hydra overrides of the distill config for every variant")
    p.add_argument("--variant", action="append", required=True, help="NAME=OVERRIDE[,OVERRIDE...]; repeat")
    p.add_argument("--frames", type=int, default=12000, help="camera frames the teacher drives for (all robots)")
    p.add_argument("--epochs", type=int, default=3)
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    args = p.parse_intermixed_args(argv)
    common = [*pin_threads(args.threads), *args.overrides]
    variants = [parse_variant(v) for v in args.variant]
    # one rollout per sensor setup, shared by its variants: (frames, the env's action count)
    frames_by_sensors: dict[str, tuple] = {}
    rows = []
    for name, overrides in variants:
        cfg = student_sensors(compose_stage("distill", [*common, *overrides]))
        torch.manual_seed(int(cfg.seed))
        key = OmegaConf.to_yaml(OmegaConf.create({"sensors": cfg.sensors, "lighting": cfg.lighting, "env": cfg.env}))
        if key not in frames_by_sensors:
            env = make_env(cfg)
            obs = env.get_observations()
            teacher, _ = load_teacher_policy(
                args.teacher, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions
            )
            started = time.perf_counter()
            in_view = scandots_in_view(env)
            frames = collect_frames(env, teacher, cfg.student.input, in_view, args.frames)[0]
            frames_by_sensors[key] = frames, env.num_actions, env.scan_pattern[in_view], env.type_names
            print(
                f"[encoder-fit] {name}: {args.frames} frames collected in {time.perf_counter() - started:.0f} s",
                flush=True,
            )
        frames, num_actions, points_in_view, type_names = frames_by_sensors[key]
        student = Student(
            OmegaConf.to_object(cfg.student), OmegaConf.to_object(cfg.neuron), int(cfg.timestep), num_actions
        )
        dcfg = cfg.distill
        fit = pretrain_encoder(
            student,
            frames,
            args.epochs,
            int(dcfg.vision_batch),
            float(dcfg.pretrain_learning_rate),
            PRETRAIN_HOLDOUT,
            float(dcfg.pretrain_firing_rate),
            torch.Generator().manual_seed(int(cfg.seed)),
            log=lambda line, n=name: print(line.replace("[distill] pretrain", f"[encoder-fit] {n}"), flush=True),
            mirror=mirror_permutation(points_in_view) if dcfg.pretrain_mirror else None,
            type_names=type_names,
            raised_weight=float(dcfg.scan_raised_weight),
            raised_height=float(dcfg.scan_raised_height),
        )
        sc = student.cfg
        rows.append(
            {
                "variant": name,
                "overrides": overrides,
                "student": sc.name,
                "encoder": sc.encoder,
                "input": sc.input,
                "spiking": sc.spiking,
                "neuron": cfg.neuron.kind if sc.spiking else "ELU",
                "timestep": int(cfg.timestep),
                "feature_dim": sc.feature_dim,
                "encoder_parameters": sum(q.numel() for q in student.encoder.parameters()),
                **fit,
            }
        )
    result = {
        "teacher": args.teacher,
        "frames": args.frames,
        "epochs": args.epochs,
        "common": args.overrides,
        "variants": rows,
    }
    types = list(dict.fromkeys(t for _, _, _, names in frames_by_sensors.values() for t in names))
    fits = [
        [
            r["variant"],
            r["student"],
            r["encoder"],
            r["neuron"],
            r["timestep"],
            r["feature_dim"],
            f"{r['encoder_parameters']:,}",
            f"{r['held_out_mse']:.4f}",
            f"{r['held_out_r2']:.3f}",
            f"{r['seconds']:.0f}",
        ]
        for r in rows
    ]
    per_type = [
        [
            r["variant"],
            *(
                f"{r[f'held_out_{t}_mse']:.4f} ({r[f'held_out_{t}_variance']:.4f})" if f"held_out_{t}_mse" in r else "-"
                for t in types
            ),
        ]
        for r in rows
    ]
    lines = [
        f"# Encoder fit: {args.frames} teacher-driven frames, {args.epochs} epochs, held-out last "
        f"{PRETRAIN_HOLDOUT:.0%}",
        "",
        *markdown_table(
            ["variant", "student", "encoder", "neuron", "T", "features", "parameters", "held-out MSE", "R^2", "fit s"],
            fits,
        ),
        "",
        "Held-out MSE per terrain type (over its frames' variance):",
        "",
        *markdown_table(["variant", *types], per_type),
    ]
    return write_report(Path(args.out), "encoder_fit", lines, result)


if __name__ == "__main__":
    main()
