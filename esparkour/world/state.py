"""One step's robot state, read once from the physics and shared by goals, rewards and observations."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np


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
    def read(
        qpos: np.ndarray,
        qvel: np.ndarray,
        xpos: np.ndarray,
        cfrc_ext: np.ndarray,
        touch: np.ndarray,
        foot_bodies: np.ndarray,
        penalised_bodies: np.ndarray,
        trunk_body: int,
        contact_threshold: float = 1.0,
    ) -> "RobotState":
        q, v = qpos.copy(), qvel.copy()  # two copies; the fields below are views of them
        derived = _derive(q, v, cfrc_ext, penalised_bodies, trunk_body, contact_threshold)
        return RobotState(
            base_pos=q[:, 0:3],
            base_quat=q[:, 3:7],
            lin_vel_world=v[:, 0:3],
            lin_vel_body=derived[:, 0:3],
            ang_vel_body=v[:, 3:6],
            projected_gravity=derived[:, 3:6],
            roll=derived[:, 6],
            pitch=derived[:, 7],
            yaw=derived[:, 8],
            dof_pos=q[:, 7:],
            dof_vel=v[:, 6:],
            foot_pos=xpos[:, foot_bodies],
            foot_force=cfrc_ext[:, foot_bodies, 3:6],
            foot_contact=touch > contact_threshold,
            body_contact=derived[:, 9],
            trunk_contact=derived[:, 10] > 0.5,
        )


@numba.njit(cache=True, fastmath=True)
def _derive(q, v, cfrc_ext, penalised, trunk, threshold):
    """Per robot in one pass (the numpy version was ~40 small calls): body-frame velocity, gravity
    direction, roll/pitch/yaw (ZYX), number of penalised bodies in contact, trunk contact."""
    n = q.shape[0]
    out = np.empty((n, 11))
    for e in range(n):
        w, x, y, z = q[e, 3], q[e, 4], q[e, 5], q[e, 6]
        # rotation matrix rows (body -> world); R^T v expresses a world vector in the body frame
        r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
        r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
        r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
        vx, vy, vz = v[e, 0], v[e, 1], v[e, 2]
        out[e, 0] = r00 * vx + r10 * vy + r20 * vz
        out[e, 1] = r01 * vx + r11 * vy + r21 * vz
        out[e, 2] = r02 * vx + r12 * vy + r22 * vz
        out[e, 3], out[e, 4], out[e, 5] = -r20, -r21, -r22
        out[e, 6] = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        out[e, 7] = np.arcsin(min(1.0, max(-1.0, 2 * (w * y - z * x))))
        out[e, 8] = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        touching = 0
        for b in penalised:
            f = cfrc_ext[e, b, 3] ** 2 + cfrc_ext[e, b, 4] ** 2 + cfrc_ext[e, b, 5] ** 2
            touching += f > 0.01  # 0.1 N
        out[e, 9] = touching
        out[e, 10] = (
            1.0
            if cfrc_ext[e, trunk, 3] ** 2 + cfrc_ext[e, trunk, 4] ** 2 + cfrc_ext[e, trunk, 5] ** 2 > threshold**2
            else 0.0
        )
    return out
