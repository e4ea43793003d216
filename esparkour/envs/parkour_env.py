"""The parkour VecEnv: N Go1 robots on a terrain grid, stepped together, implementing rsl-rl's VecEnv.

Data flows one way each step: physics -> RobotState -> goals -> rewards / terminations -> resets
(curriculum, randomisation) -> observations. Everything is vectorised over environments.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from esparkour.envs import observations as obs_terms
from esparkour.envs.config import (
    EnvConfig,
)
from esparkour.envs.curriculum import TerrainCurriculum
from esparkour.envs.goals import GoalTracker
from esparkour.envs.odometry import Odometry
from esparkour.envs.randomization import DomainRandomizer
from esparkour.envs.rewards import StepData, compute_rewards
from esparkour.envs.rotations import yaw_quat
from esparkour.envs.scan_noise import ScanNoise
from esparkour.sensors.config import LightingConfig, SensorConfig
from esparkour.sensors.suite import SensorSuite
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig
from esparkour.world.physics import BatchedPhysics
from esparkour.world.robot import JOINTS, LEGS, default_pose
from esparkour.world.scene import build_scene
from esparkour.world.state import RobotState
from esparkour.world.terrain import TerrainLayout, generate_terrain


class ParkourEnv(VecEnv):
    """rsl-rl VecEnv over ``mujoco.batch``; observation groups ``policy`` (teacher) and ``critic``."""

    def __init__(
        self,
        num_envs: int,
        env: EnvConfig,
        robot: RobotConfig,
        terrain: TerrainConfig,
        sim: SimConfig,
        seed: int = 0,
        device: str = "cpu",
        layout: TerrainLayout | None = None,
        sensors: SensorConfig | None = None,
        lighting: LightingConfig | None = None,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.cfg = {"env": env, "robot": robot, "terrain": terrain, "sim": sim}
        self.env_cfg, self.robot_cfg, self.sim_cfg = env, robot, sim
        self.num_envs = num_envs
        self.num_actions = len(JOINTS)
        self.device = torch.device(device)
        self.dt = sim.policy_dt
        self.max_episode_length = int(round(sim.episode_length_s / self.dt))
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
        self.rng = np.random.default_rng(seed)

        self.layout = layout if layout is not None else generate_terrain(terrain)
        self.model = build_scene(robot, self.layout, sim.dt)
        self.physics = BatchedPhysics(self.model, num_envs, nthread=sim.nthread)
        self.xpos = self.physics.batch.bind("xpos")
        self.xquat = self.physics.batch.bind("xquat")
        self._index_model()

        self.default_pose = default_pose(robot)
        self.action_scale = robot.action_scale
        self.goals = GoalTracker(env.commands, num_envs, self.layout.goals.shape[2])
        self.curriculum = TerrainCurriculum(
            env.curriculum, num_envs, self.layout.num_levels, self.layout.types, self.rng
        )
        self.randomizer = DomainRandomizer(
            env.randomization, self.physics, self.foot_geoms, self.trunk_body, robot.kp, robot.kd
        )
        self.scan_pattern = obs_terms.scandot_pattern(env.observations)
        self.odometry = Odometry(env.odometry, num_envs, seed)
        self.scan_noise = ScanNoise(
            env.scan_noise, num_envs, int(env.observations.scandot_x[2]), seed, self.layout.types
        )
        self.flat_column = np.array([t == "flat" for t in self.layout.types])
        sensors = sensors or SensorConfig()
        self.sensors = (
            SensorSuite(sensors, lighting or LightingConfig(), self.layout, num_envs, seed) if sensors.enabled else None
        )

        n = num_envs
        self.actions = np.zeros((n, self.num_actions))
        self.last_actions = np.zeros_like(self.actions)
        self.delayed_actions = np.zeros_like(self.actions)
        self.last_dof_vel = np.zeros((n, self.num_actions))
        self.torques = np.zeros((n, self.num_actions))
        self.last_torques = np.zeros_like(self.torques)
        self.origin = np.zeros((n, 3))
        self.stall_anchor = np.zeros((n, 2))  # where each robot stood at its last stall check
        self.motor_energy = np.zeros(n)
        self.reward_scales = env.rewards.scales()
        self.episode_sums: dict[str, np.ndarray] = {k: np.zeros(n) for k in self.reward_scales}
        self.episode_return = np.zeros(n)
        self.unstable_resets = 0
        self.last_reward_terms: dict[str, np.ndarray] = {}
        self.step_hooks: list = []  # called as hook(actions, rewards, extras) after every step (recorders)
        self.type_names = sorted(set(self.layout.types))
        self._type_of_col = np.array([self.type_names.index(t) for t in self.layout.types])
        self.finished = {
            k: np.zeros(len(self.type_names)) for k in ("episodes", "success", "fall", "time_out", "unstable_resets")
        }
        self.state: RobotState
        self.reset()

    # ------------------------------------------------------------------ model bookkeeping
    def _index_model(self) -> None:
        m = self.model
        for k, name in enumerate(JOINTS):
            if m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)] != 7 + k:
                raise ValueError(f"joint {name} is not at qpos[{7 + k}]: the MJCF must list legs as {LEGS}")
        body = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
        self.trunk_body = body("trunk")
        self.foot_bodies = np.array([body(f"{leg}_foot") for leg in LEGS])
        self.foot_geoms = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot") for leg in LEGS])
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "" for b in range(m.nbody)]
        self.penalised_bodies = np.array(
            [
                b
                for b, nm in enumerate(names)
                if any(nm == p or nm.endswith("_" + p) for p in self.robot_cfg.penalised_contact_bodies)
            ]
        )
        touch = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{leg}_touch") for leg in LEGS]
        self.touch_adr = m.sensor_adr[touch]
        self.hip_ids = np.arange(0, 12, 3)

    # ------------------------------------------------------------------ VecEnv API
    def get_observations(self) -> TensorDict:
        return self._observations()

    def reset(self) -> TensorDict:
        """Reset every environment; returns the first observations."""
        self._reset_envs(np.arange(self.num_envs))
        self.episode_length_buf.zero_()
        return self._observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        clip = self.robot_cfg.action_clip
        self.actions = np.clip(actions.detach().cpu().numpy().astype(np.float64), -clip, clip)
        taken = self.actions.copy()  # what the hooks see, whatever the resets below do to the buffers
        applied = self.delayed_actions if self.env_cfg.randomization.action_delay else self.actions
        self.delayed_actions = self.actions.copy()
        targets = self.default_pose + self.action_scale * applied
        energy, self.torques = self.physics.step(targets, self.sim_cfg.decimation, self.sim_cfg.exact_motor_energy)
        self.motor_energy += energy
        ep_len = self.episode_length_buf.numpy()
        ep_len += 1

        unstable = self.physics.unstable(self.sim_cfg.unstable_velocity)
        if unstable.any():  # never let a blown-up simulation poison the batch
            bad = np.flatnonzero(unstable)
            self.unstable_resets += len(bad)
            np.add.at(self.finished["unstable_resets"], self.track_types()[bad], 1)
            self._reset_envs(bad)
        self.state = self._read_state()
        self.goals.update(self.state.base_pos[:, :2])

        target_yaw, _ = self.goals.yaw_targets()
        data = StepData(
            state=self.state,
            goal_direction=self.goals.goal_direction(),
            target_yaw=target_yaw,
            speed_command=self.goals.speed,
            actions=self.actions,
            last_actions=self.last_actions,
            last_dof_vel=self.last_dof_vel,
            torques=self.torques,
            last_torques=self.last_torques,
            default_pose=self.default_pose,
            hip_ids=self.hip_ids,
            feet_on_edge=self.layout.heightmap.on_edge(self.state.foot_pos[..., :2]),
            dt=self.dt,
        )
        reward, terms = compute_rewards(self.reward_scales, self.env_cfg.rewards.only_positive, data)
        self.last_reward_terms = terms  # for recorders
        reward[unstable] = 0.0
        for k, v in terms.items():
            self.episode_sums[k] += v
        self.episode_return += reward

        fell = self._fell() | unstable | self._stalled(ep_len)
        success = self.goals.finished()
        time_out = (ep_len >= self.max_episode_length) & ~fell & ~success
        done = fell | success | time_out
        extras = {"time_outs": torch.from_numpy(time_out), "log": {}}
        self.last_actions = self.actions.copy()  # before the resets, which zero the rows they restart
        self.last_dof_vel = self.state.dof_vel.copy()
        self.last_torques = self.torques.copy()
        done_ids = np.flatnonzero(done)
        if len(done_ids):
            extras["log"] = self._episode_log(done_ids, fell, success)
            extras["episode_end"] = self._episode_outcome(done_ids, fell, success, time_out, unstable)
            extras["final_state"] = self._final_state(done_ids)
            self._finish_episodes(done_ids, fell)
            self._reset_envs(done_ids)
            ep_len[done_ids] = 0
        extras["log"]["Episode/unstable_resets"] = float(unstable.sum())
        self.randomizer.push(ep_len, self.dt, self.rng)
        self.odometry.measure(self.state)
        if self.sensors is not None:
            self.sensors.step(self.state)
        obs = self._observations()
        for hook in self.step_hooks:
            hook(taken, reward, extras)
        return obs, torch.from_numpy(reward.astype(np.float32)), torch.from_numpy(done), extras

    # ------------------------------------------------------------------ internals
    def _read_state(self) -> RobotState:
        p = self.physics
        return RobotState.read(
            p.qpos,
            p.qvel,
            self.xpos,
            p.cfrc_ext,
            p.sensordata[:, self.touch_adr],
            self.foot_bodies,
            self.penalised_bodies,
            self.trunk_body,
        )

    def _fell(self) -> np.ndarray:
        t = self.env_cfg.termination
        s = self.state
        fell = (
            (np.abs(s.roll) > t.max_roll_pitch)
            | (np.abs(s.pitch) > t.max_roll_pitch)
            | (s.base_pos[:, 2] < t.min_base_height)
        )
        return fell | (s.trunk_contact & t.trunk_contact)

    def _stalled(self, ep_len: np.ndarray) -> np.ndarray:
        """Robots that were commanded to move but stayed within stall_distance over the last stall_s."""
        t = self.env_cfg.termination
        if t.stall_s <= 0:
            return np.zeros(self.num_envs, dtype=bool)
        window = max(1, int(round(t.stall_s / self.dt)))
        check = (ep_len > 0) & (ep_len % window == 0) & (ep_len < self.max_episode_length)  # the end is a time-out
        moved = np.linalg.norm(self.state.base_pos[:, :2] - self.stall_anchor, axis=1)
        stalled = check & (moved < t.stall_distance) & (self.goals.speed > 0.3)
        self.stall_anchor[check] = self.state.base_pos[check, :2]
        return stalled

    def track_types(self) -> np.ndarray:
        """(N,) each robot's terrain type now, as an index into ``type_names``."""
        return self._type_of_col[self.curriculum.col]

    def course_length(self, ids: np.ndarray) -> np.ndarray:
        """Straight-line distance from each robot's origin to its last goal."""
        return np.linalg.norm(self.goals.goals[ids, -1, :2] - self.origin[ids, :2], axis=1)

    def distance_travelled(self, ids: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self.physics.qpos[ids, :2] - self.origin[ids, :2], axis=1)

    def _episode_outcome(
        self, ids: np.ndarray, fell: np.ndarray, success: np.ndarray, time_out: np.ndarray, unstable: np.ndarray
    ) -> dict[str, np.ndarray]:
        """What evaluation needs of each episode that just ended, before its robot is reset; one that the physics blew
        up in (``unstable``, reset at once) counts as a fall."""
        return {
            "ids": ids,
            "success": success[ids],
            "fall": fell[ids],
            "time_out": time_out[ids],
            "unstable": unstable[ids],
            "goals_reached": np.minimum(self.goals.index[ids], self.goals.num_goals),
            "distance_m": self.distance_travelled(ids),
            "motor_energy_j": self.motor_energy[ids].copy(),
            "length_s": self.episode_length_buf.numpy()[ids] * self.dt,
            "type": np.asarray(self.layout.types)[self.curriculum.col[ids]],
            "level": self.curriculum.level[ids].copy(),
        }

    def _final_state(self, ids: np.ndarray) -> dict[str, np.ndarray]:
        """The physics state robots ``ids`` ended their episode in, which their reset overwrites before the step hooks
        run: a recording's last frame of an episode (a fall, say) must show it, not the next episode's start."""
        p = self.physics
        return {
            "ids": ids,
            "xpos": self.xpos[ids].copy(),
            "xquat": self.xquat[ids].copy(),
            "qpos": p.qpos[ids].copy(),
            "qvel": p.qvel[ids].copy(),
            "ctrl": p.ctrl[ids].copy(),
            "torques": self.torques[ids].copy(),
        }

    def _finish_episodes(self, ids: np.ndarray, fell: np.ndarray) -> None:
        expected = np.minimum(self.goals.speed[ids] * self.sim_cfg.episode_length_s, self.course_length(ids))
        self.curriculum.update(ids, self.distance_travelled(ids), expected, fell[ids])

    def _episode_log(self, ids: np.ndarray, fell: np.ndarray, success: np.ndarray) -> dict[str, float]:
        log = {f"Episode_Reward/{k}": float(np.mean(v[ids])) for k, v in self.episode_sums.items()}
        log["Episode/terrain_level"] = float(np.mean(self.curriculum.level))
        log["Episode/success"] = float(np.mean(success[ids]))
        log["Episode/fall"] = float(np.mean(fell[ids]))
        log["Episode/goals_reached"] = float(np.mean(np.minimum(self.goals.index[ids], self.goals.num_goals)))
        types = self.track_types()[ids]
        for key, flag in (("episodes", np.ones(len(ids), bool)), ("success", success[ids]), ("fall", fell[ids])):
            np.add.at(self.finished[key], types, flag)
        np.add.at(self.finished["time_out"], types, ~success[ids] & ~fell[ids])
        for t, kind in enumerate(self.type_names):
            mask = types == t
            if mask.any():
                log[f"Success/{kind}"] = float(np.mean(success[ids][mask]))
        return log

    def drain_episode_stats(self) -> dict[str, dict[str, float]]:
        """Per terrain type: episodes finished since the last call, their success and fall rates, the robots reset
        after a physics blow-up (``unstable_resets``; their episodes count as falls too), and the mean level of the
        robots on it now (NaN where no robot is, as with fewer robots than types)."""
        stats = {}
        types = self.track_types()
        for t, kind in enumerate(self.type_names):
            n = self.finished["episodes"][t]
            levels = self.curriculum.level[types == t]
            stats[kind] = {
                "episodes": float(n),
                "level": float(levels.mean()) if len(levels) else float("nan"),
                **{k: float(self.finished[k][t] / n) if n else float("nan") for k in ("success", "fall", "time_out")},
                "unstable_resets": int(self.finished["unstable_resets"][t]),
            }
        for v in self.finished.values():
            v[:] = 0.0
        return stats

    def _reset_envs(self, ids: np.ndarray) -> None:
        """Place robots ``ids`` at the start of their (level, column) track with fresh randomisation."""
        if len(ids) == 0:
            return
        k = len(ids)
        level, col = self.curriculum.level[ids], self.curriculum.col[ids]
        origin = self.layout.origins[level, col].copy()
        origin[:, :2] += self.rng.uniform(-self.env_cfg.spawn_xy_noise, self.env_cfg.spawn_xy_noise, (k, 2))
        self.origin[ids] = origin
        self.stall_anchor[ids] = origin[:, :2]
        qpos = np.zeros((k, self.model.nq))
        qpos[:, :3] = origin + np.array([0.0, 0.0, self.robot_cfg.spawn_height])
        qpos[:, 2] += self.layout.heightmap.height(origin[:, :2])
        qpos[:, 3:7] = yaw_quat(self.rng.uniform(-self.env_cfg.spawn_yaw_noise, self.env_cfg.spawn_yaw_noise, k))
        qpos[:, 7:] = self.default_pose
        self.randomizer.randomize(ids, self.rng)
        self.physics.reset(ids, qpos, np.zeros((k, self.model.nv)), np.broadcast_to(self.default_pose, (k, 12)))
        self.goals.reset(ids, self.layout.goals[level, col], self.rng)
        self.odometry.reset(ids)
        self.scan_noise.reset(ids, col)
        if self.sensors is not None:
            self.sensors.reset(ids)
        for buf in (
            self.actions,
            self.last_actions,
            self.delayed_actions,
            self.last_dof_vel,
            self.torques,
            self.last_torques,
        ):
            buf[ids] = 0.0
        self.motor_energy[ids] = 0.0
        self.episode_return[ids] = 0.0
        for v in self.episode_sums.values():
            v[ids] = 0.0
        self.state = self._read_state()
        self.goals.observe(self.state.base_pos[:, :2])

    def _observations(self) -> TensorDict:
        s, o = self.state, self.env_cfg.observations
        target_yaw, next_yaw = self.goals.yaw_targets()
        flat = self.flat_column[self.curriculum.col]
        p, k = obs_terms.PROPRIO_DIM, len(self.scan_pattern)
        critic = np.zeros(
            (self.num_envs, p + k + obs_terms.PRIVILEGED_DIM), dtype=np.float32
        )  # [proprio | scandots | privileged]
        obs_terms.proprioception(
            o, s, target_yaw, next_yaw, self.goals.speed, flat, self.default_pose, self.last_actions, critic[:, :p]
        )
        critic[:, p : p + k] = obs_terms.scandots(o, self.scan_pattern, self.layout.heightmap, s)
        obs_terms.privileged(
            o,
            s,
            self.randomizer.friction,
            self.randomizer.added_mass,
            self.randomizer.motor_strength,
            critic[:, p + k :],
        )
        np.clip(critic, -o.clip, o.clip, out=critic)
        policy = critic[:, : p + k].copy()
        if self.scan_noise.cfg.enabled:
            seen = obs_terms.scandots(o, self.scan_pattern, self.layout.heightmap, s, self.scan_noise.offsets(s.yaw))
            policy[:, p:] = np.clip(self.scan_noise.apply(seen, self.curriculum.col), -1.0, o.scandot_ceiling)
        groups = {
            "policy": torch.from_numpy(policy),
            "critic": torch.from_numpy(critic),
            "heading": torch.from_numpy(obs_terms.heading(s)[:, None]),
            "odometry": torch.from_numpy(self.odometry.reading.copy()),
        }
        if self.sensors is not None:
            groups.update({name: torch.from_numpy(v) for name, v in self.sensors.observations().items()})
        return TensorDict(groups, batch_size=[self.num_envs])
