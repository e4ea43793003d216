"""A student's scandot errors, measured and fitted: ``python -m esparkour.diagnostics.scan_errors --student PATH``.

The student drives evaluate's world (all terrain types, 4 tracks each, fixed level, no pushes) on the training terrain
(``--terrain-seed``, 0: not the evaluation terrain) at each of ``--levels``; every policy step records the scandots
its actor sees (its estimate) against the truth. ``envs.scan_error_model`` is fitted to those pairs per terrain type
and written as ``scan_error_model.npz``, which ``env.scan_noise.model=PATH`` hands a teacher's actor in
train-teacher or evaluate. ``scan_errors.md`` / ``scan_errors.json`` report per type the estimate's MSE, the truth's
variance, the linear part's R^2, the residual's size and its lag-one correlation; the last line printed is the JSON.

    python -m esparkour.diagnostics.scan_errors --student models/student/event_snn/model.pt --levels 1 3 5 --steps 300 \
        --out runs/scan-errors [lighting=randomized]
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from esparkour.config import compose_stage
from esparkour.diagnostics.probe import (
    markdown_table,
    pin_threads,
    probe_parser,
    write_report,
)
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.envs.scan_error_model import ScanErrorModel, fit_error_model
from esparkour.errors import UserError
from esparkour.policies.student import load_student
from esparkour.policies.student_policy import drive_student
from esparkour.stages.common import DEFAULT_STUDENT


def record_estimates(env, policy, student, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Truth and estimate of the actor's scandots (steps, N, D) along a student's rollout, and ``fresh`` (steps, N):
    true where a robot's step is the first of an episode."""
    obs = env.get_observations()
    truth, estimate = [], []
    fresh = np.zeros((steps, env.num_envs), dtype=bool)
    fresh[0] = True
    with torch.no_grad():
        for t in range(steps):
            actions = policy(obs)
            truth.append(obs["policy"][:, PROPRIO_DIM:].numpy().copy())
            estimate.append(student.scan(policy.state).numpy().copy())
            obs, _, _, extras = env.step(actions)
            end = extras.get("episode_end")
            if end is not None and t + 1 < steps:
                fresh[t + 1, end["ids"]] = True
    return np.stack(truth), np.stack(estimate), fresh


def type_summary(model: ScanErrorModel, truth: np.ndarray, estimate: np.ndarray, types: np.ndarray) -> dict[str, dict]:
    """Per terrain type: the estimate's MSE, the truth's variance (a constant guess's MSE), and the fitted model's
    R^2, residual standard deviation and lag-one correlation."""
    out = {}
    for k, name in enumerate(model.types):
        m = types == name
        t, e = truth[:, m], estimate[:, m]
        cov = model.chol[k] @ model.chol[k].T
        out[name] = {
            "estimate_mse": float(((e - t) ** 2).mean()),
            "truth_variance": float(t.reshape(-1, t.shape[-1]).var(0).mean()),
            "fit_r2": float(model.fit_r2[k]),
            "residual_std": float(np.sqrt(np.diag(cov).mean())),
            "rho": float(model.rho[k]),
            "samples": int(m.sum() * len(t)),
        }
    return out


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__)
    p.add_argument("--student", default=str(DEFAULT_STUDENT))
    p.add_argument("--levels", type=int, nargs="+", default=[1, 3, 5])
    p.add_argument("--steps", type=int, default=300, help="policy steps per level")
    p.add_argument("--robots", type=int, default=16, help="robots per terrain type (a multiple of 4, the tracks)")
    p.add_argument("--terrain-seed", type=int, default=0, help="0: the training terrain")
    p.add_argument("--ridge", type=float, default=1e-3)
    args = p.parse_intermixed_args(argv)
    if args.steps < 2:
        raise UserError(f"--steps {args.steps}: the fit needs at least 2 steps")
    threads = pin_threads(args.threads)
    student, payload = load_student(args.student)
    truths, estimates, fresh, kinds = [], [], [], []
    for level in args.levels:
        started = time.perf_counter()
        cfg = compose_stage(
            "evaluate",
            [
                *threads,
                f"evaluate.level={level}",
                f"evaluate.episodes={args.robots}",
                f"evaluate.terrain_seed={args.terrain_seed}",
                *args.overrides,
            ],
        )
        env, policy = drive_student(cfg, student, payload, args.robots * len(cfg.terrain.types))
        t, e, f = record_estimates(env, policy, student, args.steps)
        truths.append(t), estimates.append(e), fresh.append(f)
        kinds.append(np.asarray(env.layout.types)[env.curriculum.col])  # evaluation keeps each robot on its type
        print(
            f"[scan-errors] level {level}: {args.steps} steps x {env.num_envs} robots in "
            f"{time.perf_counter() - started:.0f} s",
            flush=True,
        )
    truth, estimate = np.concatenate(truths, 1), np.concatenate(estimates, 1)
    types = np.concatenate(kinds)
    model = fit_error_model(truth, estimate, types, np.concatenate(fresh, 1), args.ridge, source=args.student)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "scan_error_model.npz")
    result = {
        "student": args.student,
        "levels": args.levels,
        "steps": args.steps,
        "terrain_seed": args.terrain_seed,
        "model": str(out / "scan_error_model.npz"),
        "types": type_summary(model, truth, estimate, types),
    }
    columns = ["type", "estimate MSE", "truth variance", "linear fit R^2", "residual std (m)", "lag-one correlation"]
    rows = [
        [
            name,
            f"{s['estimate_mse']:.4f}",
            f"{s['truth_variance']:.4f}",
            f"{s['fit_r2']:.3f}",
            f"{s['residual_std']:.3f}",
            f"{s['rho']:.3f}",
        ]
        for name, s in result["types"].items()
    ]
    lines = [
        f"# Scandot errors of {args.student}: levels {args.levels}, {args.steps} steps x {len(types)} robots",
        "",
        *markdown_table(columns, rows),
    ]
    return write_report(out, "scan_errors", lines, result)


if __name__ == "__main__":
    main()
