"""Row by row, what the scandots mean to the policies: ``python -m esparkour.reports.scan_rows``.

Two questions evaluate's per-terrain errors cannot answer (the scan is 12 rows of 11 scandots, x from
-0.45 to 1.2 m in the yaw-aligned base frame):

* reliance (the teacher driving): how much the teacher's actions move (MSE) when one row is replaced by
  its mean over the visited states, i.e. which rows a student must get right;
* estimates (a student driving): per row, the MSE of the scandot estimate its actor sees, the truth's
  variance (the MSE of a constant guess) and their correlation, i.e. where its estimate fails.

Both run in evaluate's world (``evaluate.level``, ``evaluate.terrain_seed``) on one terrain type, and mark the
rows' share of scandots out of the camera's view. Writes ``scan_rows.md`` and ``scan_rows.json`` to
``--out``; the last line printed is the JSON.

    python -m esparkour.reports.scan_rows --terrain gap [--student PATH] [--teacher PATH] [--level 3] [--steps 400]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from esparkour.envs.observations import PROPRIO_DIM
from esparkour.reports.tables import write_report


def _config(terrain: str, level: int, overrides: list[str]):
    from esparkour.config import compose_stage

    return compose_stage("evaluate", [f"terrain.types=[{terrain}]", f"evaluate.level={level}", *overrides])


def _rollout(env, policy, steps: int, estimate=None) -> tuple[np.ndarray, np.ndarray | None]:
    """The teacher's observations (steps * N, 185) along a rollout, and the actor's scandot estimate where given."""
    obs = env.get_observations()
    seen, estimates = [], []
    with torch.no_grad():
        for _ in range(steps):
            actions = policy(obs)
            seen.append(obs["policy"].numpy().copy())
            if estimate is not None:
                estimates.append(estimate().numpy().copy())
            obs = env.step(actions)[0]
    return np.concatenate(seen), (np.concatenate(estimates) if estimate is not None else None)


def row_reliance(teacher, observations: np.ndarray, rows: int) -> list[float]:
    """Per row, the MSE between the teacher's actions and its actions with that row set to its mean."""
    x = torch.from_numpy(observations)
    scan = x[:, PROPRIO_DIM:].reshape(len(x), rows, -1)
    with torch.no_grad():
        base = teacher({"policy": x})
        out = []
        for r in range(rows):
            ablated = scan.clone()
            ablated[:, r] = ablated[:, r].mean(0)
            out.append(float(((teacher({"policy": torch.cat([x[:, :PROPRIO_DIM], ablated.flatten(1)], 1)}) - base) ** 2).mean()))
    return out


def row_errors(truth: np.ndarray, estimate: np.ndarray, rows: int) -> dict[str, list[float]]:
    """Per row: estimate MSE, its bias (mean estimate less mean truth), the truth's variance and the correlation of
    estimate and truth (over steps, robots, columns)."""
    t, e = truth.reshape(len(truth), rows, -1), estimate.reshape(len(estimate), rows, -1)
    mse = ((e - t) ** 2).mean((0, 2))
    bias = (e - t).mean((0, 2))
    variance = t.var(0).mean(1)
    with np.errstate(invalid="ignore", divide="ignore"):  # a constant estimate has no correlation: NaN
        corr = [float(np.corrcoef(t[:, r].ravel(), e[:, r].ravel())[0, 1]) for r in range(rows)]
    return {"mse": mse.tolist(), "bias": bias.tolist(), "truth_variance": variance.tolist(), "correlation": corr}


def main(argv: list[str] | None = None) -> dict:
    from esparkour.algorithms.distillation import StudentPolicy, scandots_in_view
    from esparkour.algorithms.teacher import load_teacher_policy
    from esparkour.envs.factory import make_env
    from esparkour.policies.student import load_student
    from esparkour.stages.common import DEFAULT_TEACHER
    from esparkour.stages.distill import as_distilled, student_sensors
    from esparkour.stages.evaluate import evaluation_config

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--terrain", default="gap")
    p.add_argument("--level", type=int, default=3)
    p.add_argument("--steps", type=int, default=400, help="policy steps of 32 robots")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--student", default=None, help="a student checkpoint: also report its estimates")
    p.add_argument("--out", default=".")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    cfg = _config(args.terrain, args.level, ["threads=1", "sim.nthread=1"])
    rows = int(cfg.env.observations.scandot_x[2])
    env = make_env(evaluation_config(student_sensors(cfg)), num_envs=32)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(args.teacher, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    unseen = (~scandots_in_view(env)).reshape(rows, -1).mean(1)
    xs = np.linspace(*cfg.env.observations.scandot_x[:2], rows)
    result = {"terrain": args.terrain, "level": args.level, "steps": args.steps, "row_x_m": xs.round(3).tolist(),
              "row_unseen_share": unseen.round(3).tolist(),
              "teacher": args.teacher, "teacher_reliance": row_reliance(teacher, _rollout(env, teacher, args.steps)[0], rows)}
    if args.student:
        student, payload = load_student(args.student)
        env = make_env(evaluation_config(as_distilled(cfg, payload)), num_envs=32)
        policy = StudentPolicy(student, env)
        env.step_hooks.append(policy.after_step)
        truth, estimate = _rollout(env, policy, args.steps, lambda: student.scan(policy.state))
        truth = student.privileged_target(torch.from_numpy(truth)).numpy()  # scored on what it is asked to estimate
        result.update(student=args.student, student_rows=row_errors(truth[:, PROPRIO_DIM:], estimate, rows))
    lines = [f"# Scandot rows: {args.terrain}, level {args.level}, {args.steps} steps x 32 robots", "",
             "| row x (m) | out of view | teacher reliance (action MSE) |" + (" estimate MSE | bias (m) | truth variance | correlation |" if args.student else ""),
             "|---|---|---|" + ("---|---|---|---|" if args.student else "")]
    for r in range(rows):
        line = f"| {xs[r]:.2f} | {unseen[r]:.0%} | {result['teacher_reliance'][r]:.4f} |"
        if args.student:
            s = result["student_rows"]
            line += f" {s['mse'][r]:.4f} | {s['bias'][r]:+.3f} | {s['truth_variance'][r]:.4f} | {s['correlation'][r]:.2f} |"
        lines.append(line)
    return write_report(Path(args.out), "scan_rows", lines, result)


if __name__ == "__main__":
    main()
