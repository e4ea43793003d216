"""Observation terms: proprioception (53), scandots (132) and the critic's privileged state (DESIGN section 4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List

import numpy as np

from esparkour.envs.rotations import wrap_angle
from esparkour.envs.state import RobotState
from esparkour.world.terrain import HeightMap

PROPRIO_DIM = 53


@dataclass
class ObservationConfig:
    ang_vel_scale: float = 0.25
    dof_vel_scale: float = 0.05
    lin_vel_scale: float = 2.0
    scandot_x: List[float] = field(default_factory=lambda: [-0.45, 1.2, 12])  # start, stop, count (m, yaw-aligned)
    scandot_y: List[float] = field(default_factory=lambda: [-0.75, 0.75, 11])
    scandot_offset: float = 0.3  # value = clip(z_base - offset - h, -1, 1)
    clip: float = 100.0


def scandot_pattern(cfg: ObservationConfig) -> np.ndarray:
    """(K, 2) scan points in the yaw-aligned base frame, x-major."""
    xs = np.linspace(*cfg.scandot_x[:2], int(cfg.scandot_x[2]))
    ys = np.linspace(*cfg.scandot_y[:2], int(cfg.scandot_y[2]))
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)


def scandot_points(pattern: np.ndarray, base_xy: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World x and y (N, K) of the scan pattern around each robot."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px, py = pattern[None, :, 0], pattern[None, :, 1]
    return base_xy[:, :1] + c * px - s * py, base_xy[:, 1:2] + s * px + c * py


def scandots(cfg: ObservationConfig, pattern: np.ndarray, heightmap: HeightMap, state: RobotState) -> np.ndarray:
    x, y = scandot_points(pattern, state.base_pos[:, :2], state.yaw)
    h = heightmap.height_at(x, y)
    return np.clip(state.base_pos[:, 2:3] - cfg.scandot_offset - h, -1.0, 1.0)


def proprioception(cfg: ObservationConfig, state: RobotState, target_yaw: np.ndarray, next_yaw: np.ndarray,
                   speed: np.ndarray, flat_terrain: np.ndarray, default_pose: np.ndarray, last_actions: np.ndarray) -> np.ndarray:
    n = state.base_pos.shape[0]
    out = np.zeros((n, PROPRIO_DIM))  # filled slice by slice: one allocation instead of fifteen
    out[:, 0:3] = state.ang_vel_body * cfg.ang_vel_scale
    out[:, 3] = state.roll
    out[:, 4] = state.pitch
    out[:, 6] = wrap_angle(target_yaw - state.yaw)  # out[:, 5] and out[:, 8:10] stay 0 as in Extreme Parkour
    out[:, 7] = wrap_angle(next_yaw - state.yaw)
    out[:, 10] = speed
    out[:, 11] = flat_terrain
    out[:, 12] = ~flat_terrain
    out[:, 13:25] = state.dof_pos - default_pose
    out[:, 25:37] = state.dof_vel * cfg.dof_vel_scale
    out[:, 37:49] = last_actions
    out[:, 49:53] = state.foot_contact - 0.5
    return out


def privileged(cfg: ObservationConfig, state: RobotState, friction: np.ndarray, added_mass: np.ndarray, motor_strength: np.ndarray) -> np.ndarray:
    """Base velocity and the randomised physics the critic may see (17)."""
    return np.concatenate([state.lin_vel_body * cfg.lin_vel_scale, friction[:, None], added_mass[:, None], motor_strength - 1.0], axis=1)
