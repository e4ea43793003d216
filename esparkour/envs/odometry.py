"""The base velocity as a legged robot's state estimator reports it: the students' odometry.

Real quadrupeds fuse leg kinematics with the IMU into a base-velocity estimate (Unitree's and ANYmal's
state estimators); it drifts with foot slip and calibration. Here it is the true velocity in the yaw-aligned
base frame (x forward along the heading, z up) times a per-episode scale error on each axis, plus white
noise on every reading. The students integrate it to move their terrain memory (``policies.scan_memory``);
the teacher never sees it.
"""

from __future__ import annotations

import numpy as np

from esparkour.envs.config import OdometryConfig
from esparkour.world.state import RobotState


class Odometry:
    """One reading (N, 3) per policy step, in m/s; a separate random stream, so the world's draws do not change."""

    def __init__(self, cfg: OdometryConfig, num_envs: int, seed: int = 0):
        self.cfg = cfg
        self.rng = np.random.default_rng(seed + 104729)
        self.scale = np.ones((num_envs, 3))
        self.reading = np.zeros((num_envs, 3), dtype=np.float32)

    def reset(self, ids: np.ndarray) -> None:
        """New scale errors for the robots whose episode starts."""
        self.scale[ids] = 1.0 + self.cfg.scale_noise * self.rng.standard_normal((len(ids), 3))

    def measure(self, state: RobotState) -> np.ndarray:
        c, s = np.cos(state.yaw), np.sin(state.yaw)
        v = state.lin_vel_world
        yaw_frame = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)
        noisy = yaw_frame * self.scale + self.cfg.noise * self.rng.standard_normal(yaw_frame.shape)
        self.reading = noisy.astype(np.float32)
        return self.reading
