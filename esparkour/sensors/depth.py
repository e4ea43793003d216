"""What an active-stereo depth camera reports of the true depth under a lighting condition."""

from __future__ import annotations

import numpy as np

from esparkour.sensors.config import LightingConfig


def motion_blur(image: np.ndarray, flow: np.ndarray, exposure_s: float, taps: int = 4) -> np.ndarray:
    """Average of the image sampled back along each pixel's flow over the exposure (N, H, W)."""
    if exposure_s <= 0:
        return image
    n, h, w = image.shape
    rows, cols = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    env = np.arange(n)[:, None, None]
    acc = np.zeros_like(image)
    for k in range(taps):
        back = exposure_s * k / (taps - 1)
        r = np.clip(np.rint(rows - flow[..., 1] * back), 0, h - 1).astype(np.intp)
        c = np.clip(np.rint(cols - flow[..., 0] * back), 0, w - 1).astype(np.intp)
        acc += image[env, r, c]
    return acc / taps


def degrade_depth(
    depth: np.ndarray,
    intensity: np.ndarray,
    flow: np.ndarray,
    lighting: LightingConfig,
    max_depth: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """True z-depth (N, H, W) -> sensor depth: blur at speed, holes (0) outside the exposure range, noise."""
    out = motion_blur(depth, flow, lighting.exposure_s)
    signal = intensity / lighting.exposure_reference
    dark_limit = 10 ** (-lighting.depth_dynamic_range_db / 20)
    sigma = lighting.depth_noise * out**2 / np.sqrt(np.clip(signal, dark_limit, 1.0))
    out = np.clip(out + sigma * rng.standard_normal(out.shape, dtype=np.float32), 0.0, max_depth).astype(np.float32)
    for outside, dropout in ((signal > 1.0, lighting.glare_dropout), (signal < dark_limit, lighting.dark_dropout)):
        idx = np.flatnonzero(outside)  # draw only for the pixels outside the exposure range
        out.flat[idx[rng.random(len(idx)) < dropout]] = 0.0
    return out
