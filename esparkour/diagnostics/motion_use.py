"""Does an encoder given the body's motion use it? ``python -m esparkour.diagnostics.motion_use --checkpoint PATH``.

A phase-0 checkpoint of a student with ``student.encoder_motion`` (``policies/motion.py``) is scored on held-out
frames three ways, with its own probe: with each frame's own motion, with the motions shuffled among the frames (the
same values, each on another frame's view), and with the motion's gains at 1 and shifts at 0 (as if it had none). A
fit that falls when the motion is shuffled says the encoder reads the frame by its motion; one that holds says the
variant's rows of R^2 owe nothing to it. This compares on the same frames, so it tells far smaller differences than
two runs' curves, whose rows move by about 0.01 from report to report.

    python -m esparkour.diagnostics.motion_use --checkpoint runs/variants/encoder_motion/latest.pt \
        [--frames 16384] [--threads 2] [overrides of the distill config, e.g. recipe=event_snn_campaign]

The frames are driven by the teacher on the checkpoint's held-out terrain (``distill.pretrain_holdout_seed``) as
phase 0 drives them. Writes ``motion_use.md`` and ``motion_use.json`` to ``--out``; the last line printed is the JSON.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from esparkour.algorithms.vision_pretraining import held_out_fit
from esparkour.diagnostics.probe import held_out_teacher_frames, markdown_table, probe_parser, write_report
from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint
from esparkour.policies.student import KIND, RESUME_REQUIRED, load_student
from esparkour.stages.common import DEFAULT_TEACHER

WAYS = ("own motion", "motions shuffled among frames", "no motion (gain 1, shift 0)")


def without_motion(student):
    """A copy of ``student`` whose motion layers give gain 1 and shift 0 whatever the motion."""
    still = copy.deepcopy(student)
    with torch.no_grad():
        for layer in still.motion.layers:
            layer.weight.zero_()
            layer.bias.zero_()
    return still


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__, overrides="Hydra overrides of the distill config (the world the frames come from)")
    p.add_argument("--checkpoint", required=True, help="a phase-0 checkpoint of a student with encoder_motion")
    p.add_argument("--frames", type=int, default=0, help="held-out frames (0: the config's distill.pretrain_holdout)")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--seed", type=int, default=0, help="of the shuffle")
    args = p.parse_intermixed_args(argv)
    payload = load_checkpoint(args.checkpoint, KIND, RESUME_REQUIRED)
    state = payload.get("pretrain_state")
    student, _ = load_student(args.checkpoint)
    if state is None or not student.cfg.encoder_motion:
        raise UserError(f"{args.checkpoint}: not a phase-0 checkpoint of a student with student.encoder_motion=true")
    data, cfg, env, in_view = held_out_teacher_frames(
        student.cfg.name, student.cfg.input, args.threads, args.overrides, args.frames, args.teacher
    )
    frames = len(data["target"])
    probe = nn.Linear(student.cfg.feature_dim, int(in_view.sum()))
    probe.load_state_dict(state["probe"])
    order = torch.randperm(frames, generator=torch.Generator().manual_seed(args.seed))
    shuffled = {**data, "motion": data["motion"][order]}
    batch, types = int(cfg.distill.vision_batch), env.type_names
    fits = {
        WAYS[0]: held_out_fit(student, probe, data, slice(0, frames), batch, types),
        WAYS[1]: held_out_fit(student, probe, shuffled, slice(0, frames), batch, types),
        WAYS[2]: held_out_fit(without_motion(student), probe, data, slice(0, frames), batch, types),
    }
    shown = [t for t in types if t != "flat"]  # flat ground's scandots hardly vary: its R^2 divides by almost nothing
    lines = [
        f"# Does the encoder use the motion? {args.checkpoint}, "
        f"{state['counters']['frames']} phase-0 frames, {frames} held-out frames on terrain {cfg.terrain.seed}",
        "",
        *markdown_table(
            ["motion", "R^2", *shown],
            [
                [way, f"{fit['held_out_r2']:.3f}", *(f"{fit[f'held_out_{t}_r2']:.3f}" for t in shown)]
                for way, fit in fits.items()
            ],
        ),
    ]
    result = {
        "checkpoint": args.checkpoint,
        "phase_0_frames": state["counters"]["frames"],
        "frames": frames,
        "terrain_seed": int(cfg.terrain.seed),
        "fits": fits,
    }
    return write_report(args.out, "motion_use", lines, result)


if __name__ == "__main__":
    main()
