"""The Go1 head camera: mount, intrinsics after Extreme Parkour's crop and resize, and per-robot poses.

Extreme Parkour renders 106 x 60 at 87 deg horizontal FOV, crops ``[:-2, 4:-4]`` (58 x 98) and
resizes to 58 x 87. We cast the rays of that final image directly: fx shrinks by 87/98, fy stays,
and the principal point sits at row 30 of 58 because only the bottom two rows were cropped.
Camera frame: x forward (optical axis), y left, z up, pitched down by ``pitch_deg`` about y.
"""

from __future__ import annotations

import math

import numpy as np

from esparkour.sensors.config import CameraConfig


def pixel_directions(cfg: CameraConfig) -> np.ndarray:
    """(H*W, 3) unit rays in the camera frame, row-major from the top-left pixel."""
    fx, fy, cx, cy = cfg.intrinsics()
    cols = (np.arange(cfg.width) + 0.5 - cx) / fx
    rows = (np.arange(cfg.height) + 0.5 - cy) / fy
    u, v = np.meshgrid(cols, rows)
    d = np.stack([np.ones_like(u), -u, -v], axis=-1).reshape(-1, 3)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(N, 4) wxyz -> (N, 3, 3) body-to-world rotations."""
    w, x, y, z = quat.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def pitch_matrix(pitch: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about y that tilt the optical axis down by ``pitch`` (rad)."""
    c, s = np.cos(pitch), np.sin(pitch)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], axis=1)


def camera_poses(
    cfg: CameraConfig, base_pos: np.ndarray, base_quat: np.ndarray, pitch: np.ndarray, mount: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """World position (N, 3) and camera-to-world rotation (N, 3, 3) of each robot's camera.

    ``mount`` (N, 3) overrides the configured mount point per robot (randomised mounts).
    """
    body = quat_to_matrix(base_quat)
    mount = np.broadcast_to(np.asarray(cfg.mount, dtype=np.float64), base_pos.shape) if mount is None else mount
    origin = base_pos + np.einsum("nij,nj->ni", body, mount)
    return origin, body @ pitch_matrix(pitch)


def ground_in_view(cfg: CameraConfig, points: np.ndarray, base_height: float) -> np.ndarray:
    """Which ground points (K, 2), in the level base frame, fall inside the image at the nominal mount and pitch with
    the base ``base_height`` above flat ground: of the scandots, those the camera sees now rather than the GRU
    remembers."""
    rel = np.column_stack([points, np.zeros(len(points))]) - (
        np.asarray(cfg.mount, dtype=np.float64) + [0.0, 0.0, base_height]
    )
    cam = rel @ pitch_matrix(np.array([math.radians(cfg.pitch_deg)]))[0]  # camera-to-world rotation R: camera = R^T rel
    fx, fy, cx, cy = cfg.intrinsics()
    ahead = np.maximum(cam[:, 0], 1e-9)
    col, row = cx - fx * cam[:, 1] / ahead, cy - fy * cam[:, 2] / ahead
    return (cam[:, 0] > 0) & (col >= 0) & (col <= cfg.width) & (row >= 0) & (row <= cfg.height)
