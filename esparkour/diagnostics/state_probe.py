"""What a student's recurrent state knows of its camera's pose: ``python -m esparkour.diagnostics.state_probe``.

Each robot draws its camera's pitch offset (``sensors.camera.pitch_noise_deg``) and mount offset
(``sensors.camera.mount_noise``) at every reset, and the student is never told them: to place what it sees it must
infer them from its frames. A ridge probe from the GRU state to each offset, fitted on three quarters of the robots
and scored on the others (R^2, RMSE), says how well it does; a state that knows an offset leaves a head trained to
estimate it little to add. The student drives evaluate's world (``evaluate.level``, every terrain type). Writes
``state_probe.md`` and ``state_probe.json`` to ``--out``; the last line printed is the JSON.

    python -m esparkour.diagnostics.state_probe --student PATH [--robots 128] [--steps 300] [--settle 50] [overrides]
"""

from __future__ import annotations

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
from esparkour.policies.student import load_student
from esparkour.policies.student_policy import drive_student

RIDGE_PENALTIES = (1.0, 10.0, 100.0, 1000.0, 10000.0)


def _ridge(x: np.ndarray, y: np.ndarray, penalty: float) -> tuple[np.ndarray, float]:
    weights = np.linalg.solve(x.T @ x + penalty * np.eye(x.shape[1]), x.T @ (y - y.mean()))
    return weights, float(y.mean())


def ridge_probe(train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray, test_y: np.ndarray) -> dict[str, float]:
    """Ridge regression from standardised features, its penalty chosen on the last quarter of the training rows and
    refitted on all of them; scored on the test rows: R^2 (1 - MSE / variance) and RMSE, in the target's unit. Rows
    grouped by robot keep the choice honest: the penalty is chosen on robots the fit has not seen."""
    mean, scale = train_x.mean(0), train_x.std(0) + 1e-6
    train_x, test_x = (train_x - mean) / scale, (test_x - mean) / scale
    split = len(train_x) * 3 // 4

    def validation_mse(penalty: float) -> float:
        weights, bias = _ridge(train_x[:split], train_y[:split], penalty)
        return float(((train_x[split:] @ weights + bias - train_y[split:]) ** 2).mean())

    penalty = min(RIDGE_PENALTIES, key=validation_mse)
    weights, bias = _ridge(train_x, train_y, penalty)
    mse = float(((test_x @ weights + bias - test_y) ** 2).mean())
    return {"r2": 1.0 - mse / float(test_y.var()), "rmse": mse**0.5, "sd": float(test_y.std()), "penalty": penalty}


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__)
    p.add_argument("--student", required=True, help="a student checkpoint")
    p.add_argument("--robots", type=int, default=128)
    p.add_argument("--steps", type=int, default=300, help="policy steps of every robot")
    p.add_argument("--settle", type=int, default=50, help="first steps left out (the state has seen few frames)")
    args = p.parse_intermixed_args(argv)
    if args.robots < 8 or not 0 <= args.settle < args.steps:
        raise SystemExit("state_probe: choose --robots 8 or more and --settle below --steps")
    cfg = compose_stage("evaluate", [*pin_threads(args.threads), *args.overrides])
    env, policy = drive_student(cfg, *load_student(args.student), args.robots)
    camera = env.sensors.cfg.camera
    obs = env.get_observations()
    states, offsets = [], []
    with torch.no_grad():
        for _ in range(args.steps):
            actions = policy(obs)
            states.append(policy.state["h"][0].numpy().copy())
            offsets.append(
                np.column_stack(
                    [
                        np.degrees(env.sensors.pitch) - camera.pitch_deg,
                        1000.0 * (env.sensors.mount - np.asarray(camera.mount)),
                    ]
                )
            )
            obs = env.step(actions)[0]
    x, y = np.stack(states)[args.settle :], np.stack(offsets)[args.settle :]  # (steps, robots, .)
    fit = args.robots * 3 // 4
    flat = lambda a: a.swapaxes(0, 1).reshape(-1, a.shape[-1])  # robot by robot  # noqa: E731
    targets = {"pitch offset (deg)": 0, "mount x offset (mm)": 1, "mount y offset (mm)": 2, "mount z offset (mm)": 3}
    probes = {
        name: ridge_probe(
            flat(x[:, :fit]), flat(y[:, :fit, k : k + 1])[:, 0], flat(x[:, fit:]), flat(y[:, fit:, k : k + 1])[:, 0]
        )
        for name, k in targets.items()
        if flat(y[:, fit:, k : k + 1]).std() > 0
    }
    result = {
        "student": args.student,
        "robots": args.robots,
        "steps": args.steps,
        "settle": args.settle,
        "fitted_robots": fit,
        "probes": probes,
    }
    lines = [
        f"# What the GRU state knows: {args.robots} robots x {args.steps - args.settle} steps, probes fitted on {fit} "
        "robots",
        "",
        *markdown_table(
            ["offset", "held-out R^2", "RMSE", "its spread (sd)"],
            [[name, f"{q['r2']:.3f}", f"{q['rmse']:.2f}", f"{q['sd']:.2f}"] for name, q in probes.items()],
        ),
    ]
    return write_report(Path(args.out), "state_probe", lines, result)


if __name__ == "__main__":
    main()
