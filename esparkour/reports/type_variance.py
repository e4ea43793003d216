"""Per terrain type, how much the scandots vary while the teacher drives distill's world, and the weights that
``distill.scan_balance_cap`` gives each type's frames (``algorithms.type_balance``): ``python -m esparkour.reports.type_variance``.
Also how many of the scandots in view read raised ground (``distill.scan_raised_height`` or more above the nominal
ground), and the share of a frame's scan loss weight that ``distill.scan_raised_weight`` gives them
(``algorithms.raised_weight``).

The variances are those the type-balanced loss divides by: over all 132 scandots (the on-policy and replay losses)
and over those in the camera's view (phase 0's). Run it after changing the terrain to see which types a cap lifts.
Writes ``type_variance.md`` and ``type_variance.json`` to ``--out``; the last line printed is the JSON.

    python -m esparkour.reports.type_variance [--cap 10] [--raised-weight 5] [--steps 300] [--robots 128] [--out DIR] [overrides ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from esparkour.envs.observations import PROPRIO_DIM
from esparkour.reports.tables import write_report


def main(argv: list[str] | None = None) -> dict:
    from esparkour.algorithms.distillation import scandots_in_view
    from esparkour.algorithms.raised_weight import raised, raised_weighted_mse
    from esparkour.algorithms.teacher import load_teacher_policy
    from esparkour.algorithms.type_balance import TypeBalance
    from esparkour.config import compose_stage
    from esparkour.envs.factory import make_env
    from esparkour.policies.student import cap_scandots
    from esparkour.stages.common import DEFAULT_TEACHER
    from esparkour.stages.distill import student_sensors, without_sensors

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cap", type=float, default=10.0, help="the distill.scan_balance_cap whose weights to report")
    p.add_argument("--raised-weight", type=float, default=5.0, help="the distill.scan_raised_weight whose share to report")
    p.add_argument("--steps", type=int, default=300, help="policy steps of every robot")
    p.add_argument("--robots", type=int, default=128)
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--out", default=".")
    p.add_argument("overrides", nargs="*", help="distill config overrides, e.g. env.curriculum.max_init_level=3")
    args = p.parse_args(argv)
    if args.cap <= 0 or args.raised_weight <= 0:
        p.error(f"--cap {args.cap}, --raised-weight {args.raised_weight}: choose both above 0")
    torch.set_num_threads(1)
    cfg = compose_stage("distill", ["threads=1", "sim.nthread=1", *args.overrides])
    in_view = torch.from_numpy(scandots_in_view(make_env(student_sensors(cfg), num_envs=1)))  # the camera's view
    env = make_env(without_sensors(cfg), num_envs=args.robots)  # which driving needs no camera for
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(args.teacher, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    ceiling = float(cfg.student.scan_ceiling)  # the student's cap on what it is asked to estimate
    balances = {"all": TypeBalance(len(env.type_names), len(in_view), args.cap),
                "in_view": TypeBalance(len(env.type_names), int(in_view.sum()), args.cap)}
    raised_height = float(cfg.distill.scan_raised_height)
    raised_share = torch.zeros(2, len(env.type_names), dtype=torch.float64)  # per type, summed over frames: (raised share, their weight's share)
    clip = env.robot_cfg.action_clip
    with torch.no_grad():
        for _ in range(args.steps):
            scandots, types = cap_scandots(obs["policy"][:, PROPRIO_DIM:], ceiling), torch.from_numpy(env.track_types())
            balances["all"].update(scandots, types)
            balances["in_view"].update(scandots[:, in_view], types)
            view = scandots[:, in_view].double()
            is_raised = raised(view, raised_height).double()  # its weighted mean is the raised scandots' share of the frame's weight
            raised_share.index_add_(1, types, torch.stack([is_raised.mean(1), raised_weighted_mse(is_raised, view, args.raised_weight, raised_height)]))
            obs = env.step(teacher(obs).clamp(-clip, clip))[0]
    shares = balances["all"].count / balances["all"].count.sum()
    raised_share /= balances["all"].count.clamp(min=1)
    result = {"steps": args.steps, "robots": args.robots, "cap": args.cap, "raised_weight": args.raised_weight, "raised_height": raised_height,
              "teacher": args.teacher, "overrides": args.overrides,
              "types": {name: {"share": round(float(shares[t]), 4),
                               **{f"variance_{k}": round(float(b.type_variances()[t]), 6) for k, b in balances.items()},
                               **{f"weight_{k}": round(float(b.type_weights()[t]), 3) for k, b in balances.items()},
                               "raised_in_view": round(float(raised_share[0, t]), 4), "raised_weight_share": round(float(raised_share[1, t]), 4)}
                        for t, name in enumerate(env.type_names)}}
    lines = [f"# Scandot variance per terrain type: the teacher driving, {args.steps} steps x {args.robots} robots, cap {args.cap:g}", "",
             f"Raised: scandots in view {raised_height:g} m or more above the nominal ground; their share of the frame's weight at "
             f"scan_raised_weight {args.raised_weight:g}.", "",
             "| type | share of frames | variance, all scandots | in view | weight, all | in view | raised, in view | their weight share |",
             "|---|---|---|---|---|---|---|---|"]
    for name, row in result["types"].items():
        lines.append(f"| {name} | {row['share']:.1%} | {row['variance_all']:.5f} | {row['variance_in_view']:.5f} | "
                     f"{row['weight_all']:.2f} | {row['weight_in_view']:.2f} | {row['raised_in_view']:.1%} | {row['raised_weight_share']:.1%} |")
    return write_report(Path(args.out), "type_variance", lines, result)


if __name__ == "__main__":
    main()
