"""One step's robot state, read once from the physics and shared by goals, rewards and observations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from esparkour.envs.rotations import euler_rpy, rotate_inverse

GRAVITY_DIR = np.array([0.0, 0.0, -1.0])


@dataclass
class RobotState:
    base_pos: np.ndarray  # (N, 3) world
    base_quat: np.ndarray  # (N, 4) wxyz
    lin_vel_world: np.ndarray  # (N, 3)
    lin_vel_body: np.ndarray  # (N, 3)
    ang_vel_body: np.ndarray  # (N, 3)
    projected_gravity: np.ndarray  # (N, 3) gravity direction in the body frame
    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    dof_pos: np.ndarray  # (N, 12)
    dof_vel: np.ndarray  # (N, 12)
    foot_pos: np.ndarray  # (N, 4, 3)
    foot_force: np.ndarray  # (N, 4, 3) world-frame contact force on each foot
    foot_contact: np.ndarray  # (N, 4) bool
    body_contact: np.ndarray  # (N,) number of penalised bodies touching something
    trunk_contact: np.ndarray  # (N,) bool: the trunk itself touches something

    @staticmethod
    def read(qpos: np.ndarray, qvel: np.ndarray, xpos: np.ndarray, cfrc_ext: np.ndarray, touch: np.ndarray,
             foot_bodies: np.ndarray, penalised_bodies: np.ndarray, trunk_body: int, contact_threshold: float = 1.0) -> "RobotState":
        quat = qpos[:, 3:7]
        lin_world = qvel[:, 0:3]
        n = qpos.shape[0]
        roll, pitch, yaw = euler_rpy(quat)
        body_force = np.linalg.norm(cfrc_ext[:, penalised_bodies, 3:6], axis=-1)
        return RobotState(
            base_pos=qpos[:, 0:3].copy(),
            base_quat=quat.copy(),
            lin_vel_world=lin_world.copy(),
            lin_vel_body=rotate_inverse(quat, lin_world),
            ang_vel_body=qvel[:, 3:6].copy(),
            projected_gravity=rotate_inverse(quat, np.broadcast_to(GRAVITY_DIR, (n, 3))),
            roll=roll,
            pitch=pitch,
            yaw=yaw,
            dof_pos=qpos[:, 7:].copy(),
            dof_vel=qvel[:, 6:].copy(),
            foot_pos=xpos[:, foot_bodies].copy(),
            foot_force=cfrc_ext[:, foot_bodies, 3:6].copy(),
            foot_contact=touch > contact_threshold,
            body_contact=(body_force > 0.1).sum(axis=1),
            trunk_contact=np.linalg.norm(cfrc_ext[:, trunk_body, 3:6], axis=-1) > contact_threshold,
        )
