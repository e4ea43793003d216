"""Ego-motion optical flow from depth and camera twist (ESIM's ``computeFromDepthAndTwist``).

A static point X (camera frame) seen by a camera moving with linear velocity v and angular
velocity w moves as dX/dt = -w x X - v; its projection moves by d(pi)/dX . dX/dt. We work in the
optical frame (z along the optical axis, x right, y down), where pi(X) = (fx X/Z + cx, fy Y/Z + cy).
"""

from __future__ import annotations

import numba
import numpy as np

# our camera frame (x forward, y left, z up) -> optical frame (x right, y down, z forward)
CAM_TO_OPTICAL = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


@numba.njit(parallel=True, cache=True, fastmath=True)
def optical_flow(bearings, ray_length, lin_vel, ang_vel, fx, fy, far=1e3):
    """Flow (N, R, 2) in pixels/s (du along columns, dv along rows).

    bearings: (R, 3) unit rays in the optical frame; ray_length: (N, R) distance along each ray
    (``far`` or more where nothing was hit); lin_vel, ang_vel: (N, 3) camera twist in the optical frame.
    """
    n, r = ray_length.shape
    out = np.empty((n, r, 2), dtype=np.float32)
    for e in numba.prange(n):
        vx, vy, vz = lin_vel[e, 0], lin_vel[e, 1], lin_vel[e, 2]
        wx, wy, wz = ang_vel[e, 0], ang_vel[e, 1], ang_vel[e, 2]
        for i in range(r):
            d = min(ray_length[e, i], far)
            x, y, z = bearings[i, 0] * d, bearings[i, 1] * d, bearings[i, 2] * d
            # dX/dt = -w x X - v
            xd = -(wy * z - wz * y) - vx
            yd = -(wz * x - wx * z) - vy
            zd = -(wx * y - wy * x) - vz
            z = max(z, 1e-6)
            out[e, i, 0] = fx * (xd - x / z * zd) / z
            out[e, i, 1] = fy * (yd - y / z * zd) / z
    return out


def camera_twist(
    rot_cam: np.ndarray,
    base_lin_vel_world: np.ndarray,
    base_ang_vel_body: np.ndarray,
    body_rot: np.ndarray,
    mount: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Linear and angular velocity (N, 3) of the camera (mounted at ``mount`` (N, 3) in the trunk frame), in its optical
    frame."""
    omega_world = np.einsum("nij,nj->ni", body_rot, base_ang_vel_body)
    lever = np.einsum("nij,nj->ni", body_rot, mount)
    v_world = base_lin_vel_world + np.cross(omega_world, lever)
    to_optical = CAM_TO_OPTICAL[None] @ np.transpose(rot_cam, (0, 2, 1))
    return np.einsum("nij,nj->ni", to_optical, v_world), np.einsum("nij,nj->ni", to_optical, omega_world)
