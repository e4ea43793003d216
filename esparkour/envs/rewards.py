"""Reward terms of Extreme Parkour (DESIGN section 4), each a vectorised function of one step's data.

Every term is multiplied by its scale and by the policy dt (so scales are per second), and the
total is clipped at zero (legged_gym's ``only_positive_rewards``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from esparkour.envs.rotations import wrap_angle
from esparkour.world.state import RobotState


@dataclass
class StepData:
    """What the reward terms read; built by the env once per step."""

    state: RobotState
    goal_direction: np.ndarray  # (N, 2) unit vector to the current goal
    target_yaw: np.ndarray  # (N,)
    speed_command: np.ndarray  # (N,)
    actions: np.ndarray
    last_actions: np.ndarray
    last_dof_vel: np.ndarray
    torques: np.ndarray
    last_torques: np.ndarray
    default_pose: np.ndarray  # (12,)
    hip_ids: np.ndarray
    feet_on_edge: np.ndarray  # (N, 4) bool
    dt: float


def tracking_goal_vel(s: StepData) -> np.ndarray:
    """Speed towards the goal, capped at the command, as a fraction of it (0 or below when cmd is 0)."""
    towards = np.sum(s.goal_direction * s.state.lin_vel_world[:, :2], axis=1)
    return np.minimum(towards, s.speed_command) / np.maximum(s.speed_command, 0.1)


def tracking_yaw(s: StepData) -> np.ndarray:
    return np.exp(-np.abs(wrap_angle(s.target_yaw - s.state.yaw)))


def lin_vel_z(s: StepData) -> np.ndarray:
    return s.state.lin_vel_body[:, 2] ** 2


def ang_vel_xy(s: StepData) -> np.ndarray:
    return np.sum(s.state.ang_vel_body[:, :2] ** 2, axis=1)


def orientation(s: StepData) -> np.ndarray:
    return np.sum(s.state.projected_gravity[:, :2] ** 2, axis=1)


def dof_acc(s: StepData) -> np.ndarray:
    return np.sum(((s.state.dof_vel - s.last_dof_vel) / s.dt) ** 2, axis=1)


def collision(s: StepData) -> np.ndarray:
    return s.state.body_contact.astype(np.float64)


def action_rate(s: StepData) -> np.ndarray:
    return np.linalg.norm(s.actions - s.last_actions, axis=1)


def delta_torques(s: StepData) -> np.ndarray:
    return np.sum((s.torques - s.last_torques) ** 2, axis=1)


def torques(s: StepData) -> np.ndarray:
    return np.sum(s.torques**2, axis=1)


def hip_pos(s: StepData) -> np.ndarray:
    return np.sum((s.state.dof_pos[:, s.hip_ids] - s.default_pose[s.hip_ids]) ** 2, axis=1)


def dof_error(s: StepData) -> np.ndarray:
    return np.sum((s.state.dof_pos - s.default_pose) ** 2, axis=1)


def feet_stumble(s: StepData) -> np.ndarray:
    """A foot pushing sideways harder than 4x its normal load: it hit a vertical face."""
    f = s.state.foot_force
    return np.any(np.linalg.norm(f[..., :2], axis=-1) > 4 * np.abs(f[..., 2]), axis=1).astype(np.float64)


def feet_edge(s: StepData) -> np.ndarray:
    return np.sum(s.feet_on_edge & s.state.foot_contact, axis=1).astype(np.float64)


TERMS: dict[str, Callable[[StepData], np.ndarray]] = {
    f.__name__: f
    for f in (
        tracking_goal_vel,
        tracking_yaw,
        lin_vel_z,
        ang_vel_xy,
        orientation,
        dof_acc,
        collision,
        action_rate,
        delta_torques,
        torques,
        hip_pos,
        dof_error,
        feet_stumble,
        feet_edge,
    )
}


def compute_rewards(
    scales: dict[str, float], only_positive: bool, data: StepData
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Total reward (N,) and each scaled term (N,), both already multiplied by dt."""
    terms = {name: scale * data.dt * TERMS[name](data) for name, scale in scales.items()}
    total = np.sum(list(terms.values()), axis=0) if terms else np.zeros(data.actions.shape[0])
    if only_positive:
        total = np.maximum(total, 0.0)
    return total, terms
