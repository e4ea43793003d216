"""Domain randomisation written into per-environment model fields of the batch (``Batch.expand``)."""

from __future__ import annotations

import numpy as np

from esparkour.envs.config import RandomizationConfig
from esparkour.world.physics import BatchedPhysics


class DomainRandomizer:
    """Draws friction, payload and motor strength per environment at reset, and pushes robots."""

    def __init__(
        self,
        cfg: RandomizationConfig,
        physics: BatchedPhysics,
        foot_geoms: np.ndarray,
        trunk_body: int,
        kp: float,
        kd: float,
    ):
        self.cfg, self.physics = cfg, physics
        self.foot_geoms, self.trunk_body, self.kp, self.kd = foot_geoms, trunk_body, kp, kd
        n, nu = physics.num_envs, physics.model.nu
        self.friction = np.ones(n)
        self.added_mass = np.zeros(n)
        self.motor_strength = np.ones((n, nu))
        self._friction = physics.expand("geom_friction")
        self._mass = physics.expand("body_mass")
        self._gain = physics.expand("actuator_gainprm")
        self._bias = physics.expand("actuator_biasprm")
        self._base_mass = float(physics.model.body_mass[trunk_body])

    def randomize(self, ids: np.ndarray, rng: np.random.Generator) -> None:
        if len(ids) == 0:
            return
        c, k = self.cfg, len(ids)
        self.friction[ids] = rng.uniform(*c.friction, k)
        self.added_mass[ids] = rng.uniform(*c.added_mass, k)
        self.motor_strength[ids] = rng.uniform(*c.motor_strength, (k, self.motor_strength.shape[1]))
        self._friction[np.ix_(ids, self.foot_geoms, [0])] = self.friction[ids][:, None, None]
        self._mass[ids, self.trunk_body] = self._base_mass + self.added_mass[ids]
        self._gain[ids, :, 0] = self.kp * self.motor_strength[ids]
        self._bias[ids, :, 1] = -self.kp * self.motor_strength[ids]
        self._bias[ids, :, 2] = -self.kd * self.motor_strength[ids]
        self.physics.set_const(ids)

    def push(self, episode_steps: np.ndarray, policy_dt: float, rng: np.random.Generator) -> None:
        """Kick robots whose episode clock hits a multiple of the push interval."""
        if self.cfg.push_interval_s <= 0 or self.cfg.push_velocity <= 0:
            return
        every = max(1, int(round(self.cfg.push_interval_s / policy_dt)))
        ids = np.flatnonzero((episode_steps > 0) & (episode_steps % every == 0))
        if len(ids):
            self.physics.qvel[ids, 0:2] += rng.uniform(-self.cfg.push_velocity, self.cfg.push_velocity, (len(ids), 2))
