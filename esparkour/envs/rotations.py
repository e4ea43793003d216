"""Vectorised quaternion helpers (MuJoCo order: w, x, y, z; body to world)."""

from __future__ import annotations

import numpy as np


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions of a pure rotation about z."""
    return np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], axis=1)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi
