"""Speed commands and the goal sequence each robot follows along its track (yaw targets come from it)."""

from __future__ import annotations

import numpy as np

from esparkour.envs.config import CommandConfig


class GoalTracker:
    """Per-environment goal index, commanded speed and the targets derived from them."""

    def __init__(self, cfg: CommandConfig, num_envs: int, num_goals: int):
        self.cfg = cfg
        self.goals = np.zeros((num_envs, num_goals, 3))
        self.index = np.zeros(num_envs, dtype=np.int64)
        self.speed = np.zeros(num_envs)
        self.rows = np.arange(num_envs)

    @property
    def num_goals(self) -> int:
        return self.goals.shape[1]

    def reset(self, ids: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> None:
        self.goals[ids] = goals
        self.index[ids] = 0
        if self.cfg.fixed_speed is not None:
            self.speed[ids] = self.cfg.fixed_speed
        else:
            speed = rng.uniform(*self.cfg.speed_range, size=len(ids))
            self.speed[ids] = np.where(speed < self.cfg.zero_below, 0.0, speed)

    def _goal(self, offset: int) -> np.ndarray:
        return self.goals[self.rows, np.minimum(self.index + offset, self.num_goals - 1)]

    def target(self) -> np.ndarray:
        return self._goal(0)

    def update(self, base_xy: np.ndarray) -> np.ndarray:
        """Advance robots within the goal radius (or past the goal's line) to their next goal and cache the vectors to
        the current and next goal, which the yaw targets and the goal direction read; returns who advanced."""
        to_goal = self._goal(0)[:, :2] - base_xy
        reached = np.einsum("ni,ni->n", to_goal, to_goal) < self.cfg.goal_radius**2
        if self.cfg.pass_goal_line:
            reached |= to_goal[:, 0] <= 0.0
        reached &= self.index < self.num_goals
        self.index += reached
        self.observe(base_xy)
        return reached

    def observe(self, base_xy: np.ndarray) -> None:
        """Recompute the cached goal vectors (after an update or a reset)."""
        self.to_goal = self._goal(0)[:, :2] - base_xy
        self.to_next = self._goal(1)[:, :2] - base_xy

    def finished(self) -> np.ndarray:
        return self.index >= self.num_goals

    def yaw_targets(self) -> tuple[np.ndarray, np.ndarray]:
        """World yaw towards the current and the next goal."""
        return np.arctan2(self.to_goal[:, 1], self.to_goal[:, 0]), np.arctan2(self.to_next[:, 1], self.to_next[:, 0])

    def goal_direction(self) -> np.ndarray:
        return self.to_goal / (np.linalg.norm(self.to_goal, axis=1, keepdims=True) + 1e-6)
