"""One step's robot state, read once from the physics and shared by goals, rewards and observations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from esparkour.envs.rotations import euler_rpy, rotate_inverse



def gravity_in_body(quat: np.ndarray) -> np.ndarray:
    """R^T (0, 0, -1): minus the last row of the rotation matrix, without a general rotation."""
    w, x, y, z = quat.T
    return -np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1)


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
        q, v = qpos.copy(), qvel.copy()  # two copies; every field below is a view of them
        quat = q[:, 3:7]
        roll, pitch, yaw = euler_rpy(quat)
        pen = cfrc_ext[:, penalised_bodies, 3:6]  # fancy indexing copies
        trunk = cfrc_ext[:, trunk_body, 3:6]
        return RobotState(
            base_pos=q[:, 0:3],
            base_quat=quat,
            lin_vel_world=v[:, 0:3],
            lin_vel_body=rotate_inverse(quat, v[:, 0:3]),
            ang_vel_body=v[:, 3:6],
            projected_gravity=gravity_in_body(quat),
            roll=roll,
            pitch=pitch,
            yaw=yaw,
            dof_pos=q[:, 7:],
            dof_vel=v[:, 6:],
            foot_pos=xpos[:, foot_bodies],
            foot_force=cfrc_ext[:, foot_bodies, 3:6],
            foot_contact=touch > contact_threshold,
            body_contact=(np.einsum("nbi,nbi->nb", pen, pen) > 0.1**2).sum(axis=1),
            trunk_contact=np.einsum("ni,ni->n", trunk, trunk) > contact_threshold**2,
        )
