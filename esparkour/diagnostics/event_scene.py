"""What the event camera's images hold as the teacher drives: ``python -m esparkour.diagnostics.event_scene``.

Two figures the event models' docs rest on, measured in evaluate's world (every terrain type, ``lighting=randomized``
unless overridden):

* the **dark share**: shot noise is ``dark_boost`` (4) times stronger on pixels darker than their image's mean log
  brightness (DESIGN section 5). Until 2026-12-23 the two weights assumed half of every image dark, so an image's mean
  shot rate was ``shot_hz * (1 + 3 * dark share) / 2.5``; this gives that factor, so the old error is on record;
* the **optical flow** (px/s) of the pixels that see ground, and the ``linearized`` model's lead that follows from it:
  the model reads the gradient of the window's last image, so a moving edge's events sit where the edge ends, half
  its travel (``flow * window_s / 2`` px) ahead of the middle of the pixels whose brightness changed.

Writes ``event_scene.md`` and ``event_scene.json`` to ``--out``; the last line printed is the JSON.

    python -m esparkour.diagnostics.event_scene [--robots 20] [--steps 200] [overrides]
"""

from __future__ import annotations

import numpy as np
import torch

from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.config import compose_stage
from esparkour.diagnostics.probe import markdown_table, pin_threads, probe_parser, write_report
from esparkour.envs.factory import evaluation_config, make_env
from esparkour.policies.student_policy import student_sensors
from esparkour.sensors.events import log_intensity
from esparkour.stages.common import DEFAULT_TEACHER

DARK_BOOST = 4.0  # the dark pixels' shot-noise factor in ``_EventModel.noise``


def scene_samples(env, policy, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Along a rollout: each new image's dark share (images,), and the flow speed of every pixel that sees ground."""
    suite, shares, speeds = env.sensors, [], []
    obs = env.get_observations()
    with torch.no_grad():
        for _ in range(steps):
            obs = env.step(policy(obs))[0]
            if suite.new_frame:
                render = suite.last_render
                log_i = log_intensity(suite.cfg.event_camera, render.intensity.reshape((env.num_envs,) + suite.shape))
                shares.append((log_i < log_i.mean(axis=(1, 2), keepdims=True)).mean(axis=(1, 2)))
                seen = render.depth < suite.cfg.camera.max_depth
                speeds.append(np.linalg.norm(render.flow, axis=-1)[seen])
    return np.concatenate(shares), np.concatenate(speeds)


def _quantiles(values: np.ndarray) -> dict[str, float]:
    return {"mean": float(values.mean()), "p5": float(np.percentile(values, 5)), "p50": float(np.median(values)),
            "p95": float(np.percentile(values, 95))}  # fmt: skip


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__)
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--steps", type=int, default=200, help="policy steps (a new image every camera period)")
    args = p.parse_intermixed_args(argv)
    cfg = evaluation_config(
        student_sensors(compose_stage("evaluate", ["lighting=randomized", *pin_threads(args.threads), *args.overrides]))
    )
    env = make_env(cfg, num_envs=args.robots)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(DEFAULT_TEACHER, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    share, speed = scene_samples(env, teacher, args.steps)
    window = float(cfg.sensors.event_camera.window_s)
    figures = {
        "dark share": _quantiles(share),
        "old mean shot rate / shot_hz": _quantiles((1 + (DARK_BOOST - 1) * share) * 2 / (1 + DARK_BOOST)),
        "flow of ground pixels (px/s)": _quantiles(speed),
        "linearized lead (px)": _quantiles(speed * window / 2),
    }
    rows = [(name, *(f"{q[k]:.3f}" for k in ("mean", "p5", "p50", "p95"))) for name, q in figures.items()]
    lines = [
        f"# The event camera's scene: {share.size} images ({args.robots} robots, {args.steps} steps, "
        f"{cfg.lighting.name}, {cfg.env.commands.fixed_speed} m/s)",
        "",
        *markdown_table(["", "mean", "5 %", "median", "95 %"], rows),
    ]
    return write_report(args.out, "event_scene", lines, {"images": int(share.size), **figures})


if __name__ == "__main__":
    main()
