"""Terrain curriculum: each robot is promoted or demoted a level when its episode ends."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CurriculumConfig:
    """DESIGN section 3: start at U{0..5}; promote past 0.8, demote below 0.4 of the expected distance."""

    enabled: bool = True
    max_init_level: int = 5
    promote_fraction: float = 0.8
    demote_fraction: float = 0.4
    fixed_level: int = -1  # >= 0 pins every robot to that level (evaluation); disables the curriculum
    # share of episode ends that send the robot to a random level at or below its new one: rehearsal, so a
    # policy that climbed past a level keeps solving it (the teacher at 4940 cleared 66 % of level-6 hurdles
    # and 6 % of level-3 ones, whose robots had all moved on)
    rehearsal_fraction: float = 0.0


class TerrainCurriculum:
    """Levels and columns of every environment; the distance bar is cmd * episode time, capped by the course."""

    def __init__(self, cfg: CurriculumConfig, num_envs: int, num_levels: int, num_cols: int, rng: np.random.Generator):
        self.cfg, self.num_levels, self.num_cols, self.rng = cfg, num_levels, num_cols, rng
        if not 0.0 <= cfg.rehearsal_fraction <= 1.0:
            raise ValueError(f"env.curriculum.rehearsal_fraction={cfg.rehearsal_fraction}: choose a share in [0, 1]")
        if cfg.fixed_level >= num_levels:
            raise ValueError(f"level={cfg.fixed_level} but the terrain has levels 0..{num_levels - 1}")
        if cfg.fixed_level >= 0:
            self.level = np.full(num_envs, cfg.fixed_level, dtype=np.int64)
        else:
            self.level = rng.integers(0, min(cfg.max_init_level, num_levels - 1) + 1, num_envs)
        self.col = np.arange(num_envs) % num_cols  # spread robots evenly over the terrain types

    @property
    def active(self) -> bool:
        return self.cfg.enabled and self.cfg.fixed_level < 0

    def update(self, ids: np.ndarray, distance: np.ndarray, expected: np.ndarray, fell: np.ndarray) -> None:
        """Move robots ``ids`` whose episodes just ended; past the top level they go to a random level."""
        if not self.active or len(ids) == 0:
            return
        promote = (distance > self.cfg.promote_fraction * expected) & (expected > 0) & ~fell
        demote = (distance < self.cfg.demote_fraction * expected) & ~promote
        level = self.level[ids] + promote.astype(np.int64) - demote.astype(np.int64)
        beyond = level >= self.num_levels
        level[beyond] = self.rng.integers(0, self.num_levels, int(beyond.sum()))
        level = np.clip(level, 0, self.num_levels - 1)
        if self.cfg.rehearsal_fraction > 0:
            rehearse = self.rng.random(len(ids)) < self.cfg.rehearsal_fraction
            level[rehearse] = self.rng.integers(0, level[rehearse] + 1)
        self.level[ids] = level
