"""How a policy crosses raised obstacles: ``python -m esparkour.diagnostics.crossings``.

Two things evaluate's success rate does not say (evaluate's world, one terrain type, the teacher or a student
driving):

* foot clearance: each time a foot passes over raised ground (ground ``RAISED_HEIGHT`` m or more above where the episode
  started: a hurdle's bar; on steps and stones the whole course rises, so the report suits hurdles), the least height
  of the foot's sole above that ground during the passage. A sole at 0 stands on the obstacle; below 0 it is against
  its face (the ground under the foot's centre is the top, the foot beside it). A policy that jumps lower than its
  teacher shows it here;
* where failed episodes end: the base's x less the nearest front edge of raised ground along the track, so a bar hit
  by the front legs or trunk (about -0.2 to 0.2 m for the Go1) tells apart from one hit by the hind legs (0.2-0.45 m:
  the trunk is 0.38 m long) or a robot that stopped before it (time-outs).

Writes ``crossings.md`` and ``crossings.json`` to ``--out``; the last line printed is the JSON.

    python -m esparkour.diagnostics.crossings [--student PATH] [--terrain hurdle] [--level 3] [--robots 32] \
        [--steps 1000] [overrides]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from esparkour.algorithms.config import RAISED_HEIGHT
from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.diagnostics.probe import (
    markdown_table,
    one_terrain_config,
    pin_threads,
    probe_parser,
    write_report,
)
from esparkour.envs.factory import evaluation_config, make_env
from esparkour.policies.student import load_student
from esparkour.policies.student_policy import drive_student
from esparkour.stages.common import DEFAULT_TEACHER

LEGS = ("FL", "FR", "RL", "RR")
FAILURE_BINS = (-np.inf, -0.2, 0.0, 0.2, 0.45, np.inf)  # base x less the nearest front edge (m)


class PassageLog:
    """Per robot and foot, the least clearance of the current passage over raised ground, closed when the foot leaves it
    (vectorised over robots and feet)."""

    def __init__(self, robots: int, feet: int):
        self.current = np.full((robots, feet), np.inf)
        self.closed: list[list[float]] = [[] for _ in range(feet)]

    def update(self, over: np.ndarray, clearance: np.ndarray) -> None:
        """``over`` (N, F): a foot above raised ground now; ``clearance`` (N, F) its sole's height above the ground."""
        left = ~over & np.isfinite(self.current)
        for foot in range(self.current.shape[1]):
            self.closed[foot] += self.current[left[:, foot], foot].tolist()
        self.current[left] = np.inf
        self.current[over] = np.minimum(self.current[over], clearance[over])

    def drop(self, robots: np.ndarray) -> None:
        """Forget the open passages of ``robots`` (their episode ended: a reset is no passage)."""
        self.current[robots] = np.inf


def nearest_front_edge(
    heightmap, xy: np.ndarray, start_height: np.ndarray, reach: float = 1.5, step: float = 0.01
) -> np.ndarray:
    """Per point (N, 2), its x less the nearest x along the track (+x) where the ground rises to ``RAISED_HEIGHT`` m
    above ``start_height`` (N,) within ``reach`` m; NaN where there is none."""
    offsets = np.arange(-reach, reach + step / 2, step)
    xs = xy[:, :1] + offsets[None]
    ground = heightmap.height(np.stack([xs, np.broadcast_to(xy[:, 1:2], xs.shape)], -1).reshape(-1, 2)).reshape(
        xs.shape
    )
    raised = ground - start_height[:, None] >= RAISED_HEIGHT
    rises = raised[:, 1:] & ~raised[:, :-1]
    distance = np.where(rises, xy[:, :1] - xs[:, 1:], np.nan)
    nearest = np.argmin(np.where(rises, np.abs(distance), np.inf), 1)
    return np.where(rises.any(1), distance[np.arange(len(xy)), nearest], np.nan)


def summarise(passages: list[list[float]], failures: dict[str, list[float]], outcomes: dict[str, int]) -> dict:
    """Clearance percentiles per foot, and failed episodes by where they ended (``FAILURE_BINS``)."""
    feet = {}
    for leg, values in zip(LEGS, passages):
        v = np.asarray(values)
        feet[leg] = {
            "passages": len(v),
            **({f"p{q}": float(np.percentile(v, q)) for q in (5, 25, 50)} if len(v) else {}),
            "share_below_0.02": float((v < 0.02).mean()) if len(v) else None,
        }
    labels = [f"{lo:+.2f}..{hi:+.2f}" for lo, hi in zip(FAILURE_BINS[:-1], FAILURE_BINS[1:])]
    where = {
        kind: dict(zip(labels, np.histogram(np.asarray(d)[np.isfinite(d)], FAILURE_BINS)[0].tolist()))
        | {"none within 1.5 m": int(np.sum(~np.isfinite(d)))}
        for kind, d in failures.items()
    }
    return {"feet": feet, "outcomes": outcomes, "failures_by_base_x_less_edge_m": where}


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__)
    p.add_argument("--student", default=None, help="a student checkpoint (default: the teacher drives)")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--terrain", default="hurdle")
    p.add_argument("--level", type=int, default=3)
    p.add_argument("--robots", type=int, default=32)
    p.add_argument("--steps", type=int, default=1000, help="policy steps of every robot (1000: one 20 s episode)")
    args = p.parse_intermixed_args(argv)
    cfg = one_terrain_config(args.terrain, args.level, [*pin_threads(args.threads), *args.overrides])
    if args.student:
        env, policy = drive_student(cfg, *load_student(args.student), args.robots)
    else:
        env = make_env(evaluation_config(cfg), num_envs=args.robots)
        policy, _ = load_teacher_policy(
            args.teacher, {k: int(v.shape[1]) for k, v in env.get_observations().items()}, env.num_actions
        )
    radius = env.physics.model.geom_size[env.foot_geoms, 0]
    heightmap = env.layout.heightmap
    start = heightmap.height(env.state.base_pos[:, :2])
    log = PassageLog(args.robots, len(LEGS))
    outcomes = {"success": 0, "fall": 0, "time_out": 0}
    failures: dict[str, list[float]] = {"fall": [], "time_out": []}
    obs = env.get_observations()
    with torch.no_grad():
        for _ in range(args.steps):
            base = env.state.base_pos.copy()
            obs, _, _, extras = env.step(policy(obs))
            feet = env.state.foot_pos
            ground = heightmap.height(feet[..., :2].reshape(-1, 2)).reshape(feet.shape[:2])
            log.update(ground - start[:, None] >= RAISED_HEIGHT, feet[..., 2] - radius - ground)
            end = extras.get("episode_end")
            if end is None:
                continue
            ids = end["ids"]
            log.drop(ids)
            edge = nearest_front_edge(heightmap, base[ids, :2], start[ids])
            for kind in outcomes:
                outcomes[kind] += int(end[kind].sum())
            for kind in failures:
                failures[kind] += edge[end[kind]].tolist()
            start[ids] = heightmap.height(env.state.base_pos[ids, :2])  # where each new episode starts
    result = {
        "policy": args.student or args.teacher,
        "terrain": args.terrain,
        "level": args.level,
        "robots": args.robots,
        "steps": args.steps,
        **summarise(log.closed, failures, outcomes),
    }
    columns = list(next(iter(result["failures_by_base_x_less_edge_m"].values())))
    clearance = ["foot", "passages over raised ground", "clearance p5 (m)", "p25", "p50", "share below 0.02 m"]
    feet = [
        [
            leg,
            f["passages"],
            *(
                [f"{f[k]:.3f}" for k in ("p5", "p25", "p50")] + [f"{f['share_below_0.02']:.2f}"]
                if f["passages"]
                else ["", "", "", ""]
            ),
        ]
        for leg, f in result["feet"].items()
    ]
    ends = [[kind, *bins.values()] for kind, bins in result["failures_by_base_x_less_edge_m"].items()]
    lines = [
        f"# Crossings: {result['policy']} on {args.terrain}, level {args.level}, {args.robots} robots x {args.steps} "
        "steps",
        "",
        *markdown_table(clearance, feet),
        "",
        f"Episodes: {outcomes['success']} succeeded, {outcomes['fall']} fell, {outcomes['time_out']} timed out.",
        "",
        "Failed episodes by where the base ended: its x less the nearest front edge of raised ground (m)",
        "",
        *markdown_table(["ended", *columns], ends),
    ]
    return write_report(Path(args.out), "crossings", lines, result)


if __name__ == "__main__":
    main()
