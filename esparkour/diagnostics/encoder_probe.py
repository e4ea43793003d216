"""Which encoder reads the terrain better, on the same frames? ``python -m esparkour.diagnostics.encoder_probe``.

Each checkpoint's encoder, frozen, reads the same teacher-driven frames on the held-out terrain
(``distill.pretrain_holdout_seed``). A ridge probe from its features to the in-view scandots is fitted on the first
half of the frames and scored on the second, overall and per terrain type. Phase 0's own rows cannot compare two
runs this finely: each run scores its own frames with its own probe, and a DAgger checkpoint or an older
``pretrained.pt`` has no phase-0 state at all. Here every encoder gets the same frames and the same kind of probe.

    python -m esparkour.diagnostics.encoder_probe --checkpoint campaigns/student_9bca28c/pretrained.pt \
        --checkpoint campaigns/event_snn/pretrained_400000.pt [--frames 16384] [--threads 2] \
        [overrides of the distill config, e.g. lighting=randomized]

Writes ``encoder_probe.md`` and ``encoder_probe.json`` to ``--out``; the last line printed is the JSON.
"""

from __future__ import annotations

import torch
from torch import nn

from esparkour.algorithms.vision_pretraining import held_out_fit
from esparkour.diagnostics.probe import held_out_teacher_frames, markdown_table, probe_parser, write_report
from esparkour.errors import UserError
from esparkour.policies.student import load_student
from esparkour.stages.common import DEFAULT_TEACHER


def linear_probe(features: torch.Tensor, target: torch.Tensor, ridge: float) -> nn.Linear:
    """The linear map (with bias) from ``features`` (N, F) to ``target`` (N, K) of least squared error plus ``ridge``
    times the mean feature variance times the weights' squared norm (so ``ridge`` does not depend on the features'
    scale)."""
    mean_x, mean_y = features.mean(0), target.mean(0)
    x, y = (features - mean_x).double(), (target - mean_y).double()
    gram = x.T @ x
    gram += ridge * torch.trace(gram) / len(gram) * torch.eye(len(gram), dtype=gram.dtype)
    weight = torch.linalg.solve(gram, x.T @ y).T.float()
    probe = nn.Linear(features.shape[1], target.shape[1])
    with torch.no_grad():
        probe.weight.copy_(weight)
        probe.bias.copy_(mean_y - weight @ mean_x)
    return probe


def encoder_features(student, data: dict, part: slice, batch: int) -> torch.Tensor:
    """The frozen encoder's features (N, F) of frames ``part`` of ``data``."""
    student.encoder.eval()
    with torch.no_grad():
        return torch.cat(
            [
                student.encode(
                    data["frame"][i : min(i + batch, part.stop)], data["motion"][i : min(i + batch, part.stop)]
                )
                for i in range(part.start, part.stop, batch)
            ]
        )


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__, overrides="Hydra overrides of the distill config (the world the frames come from)")
    p.add_argument(
        "--checkpoint", action="append", required=True, help="a student checkpoint (repeat the flag to compare several)"
    )
    p.add_argument(
        "--frames", type=int, default=0, help="frames, half to fit, half to score (0: distill.pretrain_holdout)"
    )
    p.add_argument("--ridge", type=float, default=1e-3, help="the probe's ridge, relative to the features' variance")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    args = p.parse_intermixed_args(argv)
    students = [load_student(path)[0] for path in args.checkpoint]
    inputs = {student.cfg.input for student in students}
    if len(inputs) != 1:
        raise UserError(f"--checkpoint: the students read different inputs ({', '.join(sorted(inputs))})")
    if 0 < args.frames < 64:
        raise UserError(f"--frames={args.frames}: give at least 64 (half fit the probe, half score it)")
    data, cfg, env, _ = held_out_teacher_frames(
        students[0].cfg.name, inputs.pop(), args.threads, args.overrides, args.frames, args.teacher
    )
    frames = len(data["target"])
    fit_part, test_part = slice(0, frames // 2), slice(frames // 2, frames)
    batch, types = int(cfg.distill.vision_batch), env.type_names
    fits = {}
    for path, student in zip(args.checkpoint, students):
        probe = linear_probe(encoder_features(student, data, fit_part, batch), data["target"][fit_part], args.ridge)
        fits[path] = held_out_fit(student, probe, data, test_part, batch, types)
    shown = [t for t in types if t != "flat"]  # flat ground's scandots hardly vary: its R^2 divides by almost nothing
    lines = [
        f"# Encoders on the same frames: {frames} frames on terrain {cfg.terrain.seed} (a ridge probe fitted on the "
        f"first half, scored on the second), lighting {cfg.lighting.name}",
        "",
        *markdown_table(
            ["checkpoint", "R^2", *shown, "worst type"],
            [
                [
                    f"`{path}`",
                    f"{fit['held_out_r2']:.3f}",
                    *(f"{fit[f'held_out_{t}_r2']:.3f}" for t in shown),
                    min(shown, key=lambda t: fit[f"held_out_{t}_r2"]),
                ]
                for path, fit in fits.items()
            ],
        ),
    ]
    result = {"frames": frames, "terrain_seed": int(cfg.terrain.seed), "ridge": args.ridge, "fits": fits}
    return write_report(args.out, "encoder_probe", lines, result)


if __name__ == "__main__":
    main()
