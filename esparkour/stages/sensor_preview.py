"""``esparkour sensor-preview``: depth and event frames of one robot under every lighting condition.

The robot is moved as a camera dolly (its trunk glides along the track centre at the commanded
speed, following the ground, never dipping into pits), so the pictures show the sensors and not a
policy. Writes ``sensors.png`` (rows: depth and events per condition; columns: 10 Hz frames) and
``sensors.npz`` (the frames) to the run directory.
"""

from __future__ import annotations

import copy

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from esparkour.config import CONDITIONS, config_dir
from esparkour.envs.factory import make_env
from esparkour.reports.sensor_strip import plot_sensor_strip
from esparkour.sensors.config import LightingConfig
from esparkour.sensors.suite import SensorSuite
from esparkour.stages.checks import check_inputs
from esparkour.stages.common import run_dir


def dolly(env, suite: SensorSuite, speed: float, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Glide robot 0 forward at ``speed`` m/s for ``frames`` camera periods; returns its depth and event frames."""
    state = copy.deepcopy(env.state)  # every condition starts from the same pose
    start = state.base_pos.copy()
    height = start[:, 2] - np.maximum(env.layout.heightmap.height(start[:, :2]), 0.0)
    period = suite.cfg.camera.period_steps
    depth, events = [], []
    for k in range(frames * period):
        t = (k + 1) * env.dt
        state.base_pos[:, 0] = start[:, 0] + speed * t
        state.base_pos[:, 2] = np.maximum(env.layout.heightmap.height(state.base_pos[:, :2]), 0.0) + height
        state.lin_vel_world[:] = [speed, 0.0, 0.0]
        if suite.step(state):
            depth.append(suite.depth_frame[0].copy())
            events.append(suite.event_frame[0].copy())
    return np.stack(depth), np.stack(events)


def run(cfg: DictConfig) -> None:
    check_inputs("sensor-preview", cfg)
    with open_dict(cfg):
        cfg.env.curriculum.fixed_level = cfg.evaluate.level
        cfg.env.spawn_xy_noise = cfg.env.spawn_yaw_noise = 0.0
    env = make_env(cfg, num_envs=1)
    sensors = OmegaConf.to_object(cfg.sensors)
    sensors.depth = sensors.events = True
    rows, totals = {}, {}
    for name in CONDITIONS:
        path = config_dir() / "lighting" / f"{name}.yaml"
        lighting = LightingConfig(**OmegaConf.to_container(OmegaConf.load(path)))
        suite = SensorSuite(sensors, lighting, env.layout, 1, seed=int(cfg.seed))
        suite.reset(np.arange(1))
        rows[name] = dolly(env, suite, cfg.evaluate.speed * lighting.speed_scale, frames=6)
        totals[name] = {
            "events_per_frame": float(rows[name][1].sum() / len(rows[name][1])),
            "depth_holes": float((rows[name][0] == 0).mean()),
        }
    out = run_dir()
    kind = env.layout.types[env.curriculum.col[0]]
    plot_sensor_strip(
        rows,
        out / "sensors.png",
        sensors.camera.max_depth,
        f"{kind} track, level {cfg.evaluate.level}, {cfg.evaluate.speed} m/s, event model {sensors.event_camera.model}",
    )
    np.savez_compressed(
        out / "sensors.npz",
        **{f"{k}_depth": v[0] for k, v in rows.items()},
        **{f"{k}_events": v[1] for k, v in rows.items()},
    )
    for name, t in totals.items():
        print(
            f"[sensor-preview] {name:<12} events/frame {t['events_per_frame']:8.0f}  depth holes "
            f"{100 * t['depth_holes']:5.1f} %"
        )
    print(f"[sensor-preview] {out / 'sensors.png'}")
