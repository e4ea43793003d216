"""Observation terms: proprioception (53), scandots (132), the critic's privileged state (DESIGN section 4) and the
heading."""

from __future__ import annotations

import numpy as np

from esparkour.envs.config import ObservationConfig
from esparkour.envs.rotations import wrap_angle
from esparkour.world.state import RobotState
from esparkour.world.terrain import HeightMap

PROPRIO_DIM = 53


def scandot_pattern(cfg: ObservationConfig) -> np.ndarray:
    """(K, 2) scan points in the yaw-aligned base frame, x-major."""
    xs = np.linspace(*cfg.scandot_x[:2], int(cfg.scandot_x[2]))
    ys = np.linspace(*cfg.scandot_y[:2], int(cfg.scandot_y[2]))
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)


def scandots(
    cfg: ObservationConfig,
    pattern: np.ndarray,
    heightmap: HeightMap,
    state: RobotState,
    xy_offset: np.ndarray | None = None,
) -> np.ndarray:
    """(N, K) scandot values; ``xy_offset`` (N, 2) reads each robot's grid that far away in the world
    (``ScanNoise``)."""
    xy = state.base_pos[:, :2] if xy_offset is None else state.base_pos[:, :2] + xy_offset
    h = heightmap.height_around(xy, state.yaw, pattern)
    return np.clip(state.base_pos[:, 2:3] - cfg.scandot_offset - h, -1.0, cfg.scandot_ceiling)


def proprioception(
    cfg: ObservationConfig,
    state: RobotState,
    target_yaw: np.ndarray,
    next_yaw: np.ndarray,
    speed: np.ndarray,
    flat_terrain: np.ndarray,
    default_pose: np.ndarray,
    last_actions: np.ndarray,
    out: np.ndarray,
) -> np.ndarray:
    """Fill ``out`` (N, 53), zeros where Extreme Parkour keeps constant zeros, slice by slice."""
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


def heading(state: RobotState) -> np.ndarray:
    """(N,) the base's yaw about the track's axis (+x), as an IMU and odometry measure it: the students' compass."""
    return wrap_angle(state.yaw).astype(np.float32)


PRIVILEGED_DIM = 17


def privileged(
    cfg: ObservationConfig,
    state: RobotState,
    friction: np.ndarray,
    added_mass: np.ndarray,
    motor_strength: np.ndarray,
    out: np.ndarray,
) -> np.ndarray:
    """Fill ``out`` (N, 17): base velocity and the randomised physics the critic may see."""
    out[:, 0:3] = state.lin_vel_body * cfg.lin_vel_scale
    out[:, 3] = friction
    out[:, 4] = added_mass
    out[:, 5:] = motor_strength - 1.0
    return out
