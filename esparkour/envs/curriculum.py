"""Terrain curriculum: each robot is promoted or demoted a level when its episode ends."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from esparkour.envs.config import CurriculumConfig


def spread_over_types(num_envs: int, column_types: np.ndarray) -> np.ndarray:
    """Each robot's first column: one robot a column in turn, and the robots left over (fewer than the columns) dealt
    to the types in turn, so that no type has more than one robot more than another. Why: dealt to the columns alone,
    distillation's 32 robots on 5 types x 4 columns were 8 / 8 / 8 / 4 / 4 (parkour and flat ground 4), and with
    ``resample`` a robot keeps its type all run long. With whole rounds (evaluation) every column has as many."""
    num_cols = len(column_types)
    col = np.arange(num_envs) % num_cols
    rounds = num_envs // num_cols * num_cols
    names = list(dict.fromkeys(column_types.tolist()))
    of_type = [np.flatnonzero(column_types == t) for t in names]
    left = np.arange(num_envs - rounds)
    col[rounds:] = [of_type[k % len(names)][(k // len(names)) % len(of_type[k % len(names)])] for k in left]
    return col


class TerrainCurriculum:
    """Levels and columns of every environment; the distance bar is cmd * episode time, capped by the course.
    ``column_types`` names each terrain column's type."""

    def __init__(
        self,
        cfg: CurriculumConfig,
        num_envs: int,
        num_levels: int,
        column_types: Sequence[str],
        rng: np.random.Generator,
    ):
        self.cfg, self.num_levels, self.num_cols, self.rng = cfg, num_levels, len(column_types), rng
        types = np.asarray(column_types)
        # for each column, the columns of its type (``resample``), padded with the first: (num_cols, most columns of a
        # type)
        same = [np.flatnonzero(types == t) for t in types]
        self._same_type = np.array([np.resize(c, max(map(len, same))) for c in same])
        self._same_type_count = np.array([len(c) for c in same])
        if not 0 <= cfg.min_init_level <= min(cfg.max_init_level, num_levels - 1):
            raise ValueError(
                f"env.curriculum.min_init_level={cfg.min_init_level}: choose a level in 0..max_init_level "
                f"({min(cfg.max_init_level, num_levels - 1)})"
            )
        if cfg.fixed_level >= num_levels:
            raise ValueError(f"level={cfg.fixed_level} but the terrain has levels 0..{num_levels - 1}")
        if cfg.fixed_level >= 0:
            self.level = np.full(num_envs, cfg.fixed_level, dtype=np.int64)
        else:
            self.level = self._initial_levels(num_envs)
        self.col = spread_over_types(num_envs, types)

    @property
    def active(self) -> bool:
        return self.cfg.enabled and self.cfg.fixed_level < 0

    @property
    def resampling(self) -> bool:
        """A frozen curriculum (not an evaluation's fixed level) that redraws level and track at episode ends."""
        return self.cfg.resample and not self.cfg.enabled and self.cfg.fixed_level < 0

    def _initial_levels(self, count: int) -> np.ndarray:
        return self.rng.integers(self.cfg.min_init_level, min(self.cfg.max_init_level, self.num_levels - 1) + 1, count)

    def update(self, ids: np.ndarray, distance: np.ndarray, expected: np.ndarray, fell: np.ndarray) -> None:
        """Move robots ``ids`` whose episodes just ended; past the top level they go to a random level."""
        if self.resampling and len(ids):
            self.level[ids] = self._initial_levels(len(ids))
            pick = (self.rng.random(len(ids)) * self._same_type_count[self.col[ids]]).astype(np.int64)
            self.col[ids] = self._same_type[self.col[ids], pick]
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
