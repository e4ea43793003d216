"""Scandots as a student estimates them, for the teacher's actor: shifted, blurred, flattened and noisy.

Why: handed the shipped student's own estimates of the yaw and scandots, the shipped teacher's actor cleared 15.6 % of
level-3 hurdles and 28.1 % of gaps (``evaluate.student_actor=teacher``), where it clears all of them on the truth. A
student copies a teacher that needs sharp, well-placed bars. PPO on degraded scandots (``env.scan_noise``, in
train-teacher) can teach the teacher to act on what a camera-made estimate gives. The critic's scandots stay true.

Each degraded episode draws, per robot, a shift of the grid along its heading (the estimate's misplaced rows), a blur
along the rows (a bar spread over several), and a gain on each frame's deviations from its median (a bar drawn at a
fraction of its height); every step adds white noise. The draws hold for the episode, as a student's errors persist.

With ``model`` (a file from ``python -m esparkour.diagnostics.scan_errors``) the degraded episodes draw a student's own
errors instead, fitted per terrain type (``envs.scan_error_model``), and the four parametric keys are unused.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from esparkour.envs.config import ScanNoiseConfig
from esparkour.envs.scan_error_model import FittedScanErrors, ScanErrorModel


class ScanNoise:
    """Per-robot degradation of a (N, rows * cols) scandot grid, drawn at each episode start."""

    def __init__(self, cfg: ScanNoiseConfig, num_envs: int, rows: int, seed: int, column_types: Sequence[str] = ()):
        """``column_types``: each terrain column's type, which a fitted ``model`` draws its errors by."""
        self.cfg, self.rows = cfg, rows
        self.rng = np.random.default_rng([seed, 0x5CA7])  # its own stream: the env's draws stay as without it
        self.fitted = None
        if cfg.enabled and cfg.model:
            try:
                model = ScanErrorModel.load(cfg.model)
                self.fitted = FittedScanErrors(model, column_types, num_envs, self.rng)
            except ValueError as err:
                raise ValueError(f"env.scan_noise.model={cfg.model}: {err}") from err
        self.shift = np.zeros(num_envs)
        self.gain = np.ones(num_envs)
        self.noisy = np.zeros(num_envs, dtype=bool)
        self.blur = np.broadcast_to(np.eye(rows), (num_envs, rows, rows)).copy()  # row-mixing matrices

    def reset(self, ids: np.ndarray, columns: np.ndarray) -> None:
        """New draws for robots ``ids`` starting an episode on terrain ``columns``."""
        if not self.cfg.enabled or len(ids) == 0:
            return
        c, k = self.cfg, len(ids)
        degraded = self.rng.random(k) < c.episode_fraction
        self.noisy[ids] = degraded
        if self.fitted is not None:
            self.fitted.reset(ids, columns)
            return
        self.shift[ids] = np.where(degraded, self.rng.uniform(*c.shift_m, k), 0.0)
        self.gain[ids] = np.where(degraded, self.rng.uniform(*c.gain, k), 1.0)
        sigma = np.where(degraded, self.rng.uniform(*c.blur_cells, k), 0.0)
        self.blur[ids] = blur_matrices(sigma, self.rows)

    def offsets(self, yaw: np.ndarray) -> np.ndarray:
        """(N, 2) world-frame offsets that move each robot's scan grid by its shift along its heading."""
        return self.shift[:, None] * np.stack([np.cos(yaw), np.sin(yaw)], 1)

    def apply(self, values: np.ndarray, columns: np.ndarray) -> np.ndarray:
        """Blur, flatten and add noise to scandots (N, rows * cols) read at the shifted grid, or draw the fitted model's
        errors for each robot's terrain ``columns``; clean robots pass as they are."""
        if self.fitted is not None:
            return self.fitted.apply(values, columns, self.noisy)
        n = len(values)
        grid = np.einsum("nij,njc->nic", self.blur, values.reshape(n, self.rows, -1)).reshape(n, -1)
        median = np.median(grid, axis=1, keepdims=True)
        grid = median + self.gain[:, None] * (grid - median)
        noise = self.rng.normal(0.0, self.cfg.std, grid.shape) * self.noisy[:, None]
        return np.where(self.noisy[:, None], grid + noise, values).astype(values.dtype)


def blur_matrices(sigma: np.ndarray, rows: int) -> np.ndarray:
    """(N, rows, rows) Gaussian smoothing along the rows, each row's weights summing to 1 (sigma 0: the identity)."""
    d = np.arange(rows)[:, None] - np.arange(rows)[None, :]
    s = np.maximum(sigma, 1e-6)[:, None, None]
    w = np.exp(-0.5 * (d[None] / s) ** 2)
    return w / w.sum(2, keepdims=True)
