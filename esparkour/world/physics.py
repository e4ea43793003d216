"""Batched MuJoCo physics: N copies of one model stepped together on all cores with ``mujoco.batch``."""

from __future__ import annotations

import mujoco
import mujoco.batch
import numpy as np


def motor_energy(torques: np.ndarray, start_vel: np.ndarray, vel_after: np.ndarray, dt: float) -> np.ndarray:
    """Joint motor energy sum_k sum_j |tau_kj * qdot_kj| dt over substeps k (DESIGN section 9).

    ``torques`` (N, S, J) are those of each substep, which act at the velocity the substep started
    from: ``start_vel`` (N, J) for the first, ``vel_after`` (N, S, J) of the previous one after that.
    """
    vel_at_torque = np.concatenate([start_vel[:, None], vel_after[:, :-1]], axis=1)
    return np.abs(torques * vel_at_torque).sum(axis=(1, 2)) * dt


class BatchedPhysics:
    """Live (N, ...) views of the state of N simulations, and substep-accurate motor power.

    The free joint comes first: qpos = [base xyz, base quat wxyz, 12 joints], qvel = [world linear
    velocity, body angular velocity, 12 joint velocities].
    """

    def __init__(self, model: mujoco.MjModel, num_envs: int, nthread: int = 0):
        self.model = model
        self.batch = mujoco.batch.Batch(model, num_envs, nthread=nthread)
        self.num_envs = num_envs
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.qacc_warmstart = self.batch.bind("qacc_warmstart")
        self.actuator_force = self.batch.bind("actuator_force")
        self.cfrc_ext = self.batch.bind("cfrc_ext")
        self.sensordata = self.batch.bind("sensordata")
        self.time = self.batch.bind("time")
        self.blown_up = np.zeros(num_envs, dtype=bool)  # MuJoCo reset or refused these during the last step
        self._record: dict | None = None

    def expand(self, name: str) -> np.ndarray:
        """Per-environment values of a model field (for domain randomisation)."""
        return self.batch.expand(name)

    def set_const(self, ids: np.ndarray) -> None:
        self.batch.set_const(ids)

    def step(self, targets: np.ndarray, substeps: int, exact_energy: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Hold joint targets for ``substeps`` physics steps.

        Returns the motor energy sum |tau qdot| dt (N,) and the last torques (N, 12). With
        ``exact_energy`` one ``rollout`` call records every substep's torques and velocities (about
        15 % dearer than bare stepping); without, one ``step`` call and the energy is the last
        substep's power times the policy period (what training needs: it never reads the energy).
        """
        self.ctrl[:] = targets
        dt = self.model.opt.timestep
        start_vel = self.qvel[:, 6:].copy() if exact_energy else None
        time_before = self.time.copy()
        self.blown_up[:] = False
        try:
            if exact_energy:
                self._record = self.batch.rollout(substeps, record=("actuator_force", "qvel"), out=self._record)
            else:
                self.batch.step(nstep=substeps)
        except mujoco.batch.SimulationError as err:
            self.blown_up[np.asarray(getattr(err, "ids", []), dtype=np.int64)] = True
            self._record = None
            return np.zeros(self.num_envs), self.actuator_force.copy()
        # a diverged simulation stops stepping (rollout) or is reset to time 0 (MuJoCo): time falls behind
        self.blown_up |= self.time < time_before + (substeps - 0.5) * dt
        if not exact_energy:
            torques = self.actuator_force.copy()
            return np.abs(torques * self.qvel[:, 6:]).sum(axis=1) * dt * substeps, torques
        force, vel = self._record["actuator_force"], self._record["qvel"][:, :, 6:]
        return motor_energy(force, start_vel, vel, dt), force[:, -1].copy()

    def reset(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Overwrite the state of simulations ``ids`` (sorted, unique) and recompute their derived fields."""
        if len(ids) == 0:
            return
        self.qpos[ids] = qpos
        self.qvel[ids] = qvel
        self.ctrl[ids] = ctrl
        self.qacc_warmstart[ids] = 0.0
        self.batch.forward(ids=ids)

    def unstable(self, limit: float) -> np.ndarray:
        """(N,) True where the state is not finite or moves implausibly fast."""
        with np.errstate(invalid="ignore"):  # NaN fails every comparison, so "not below" catches it
            calm = (np.abs(self.qvel).max(axis=1) < limit) & np.isfinite(self.qpos.sum(axis=1))
        return ~calm | self.blown_up
