"""Record chosen robots of a running env into MCAP and Rerun files, one pair of files per robot."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from esparkour.recording.config import RecordConfig
from esparkour.recording.snapshot import Step, robot_scene
from esparkour.sensors.events import event_list


def unique_path(path: Path) -> Path:
    """``path``, or ``name-1.ext``, ``name-2.ext``... if it exists: a rerun never overwrites a recording."""
    k, candidate = 0, path
    while candidate.exists():
        k += 1
        candidate = path.with_name(f"{path.stem}-{k}{path.suffix}")
    return candidate


def is_recording(cfg) -> bool:
    """Whether a record config (dataclass or DictConfig) asks for any file: a format on and a robot."""
    return bool((cfg.mcap or cfg.rerun) and cfg.robots > 0)


def pick_robots(types_of_env: list[str], count: int) -> list[int]:
    """Up to ``count`` robot ids, covering distinct terrain types before repeating any."""
    picked, seen = [], set()
    for i, kind in enumerate(types_of_env):
        if kind not in seen:
            picked.append(i)
            seen.add(kind)
    picked += [i for i in range(len(types_of_env)) if i not in picked]
    return picked[:count]


class RolloutRecorder:
    """One pair of files per recorded robot. With ``episodes``, a robot's files close once it has ended that many
    episodes: evaluate scores each robot's first episode only, so what it does after that is no part of the run."""

    def __init__(
        self,
        cfg: RecordConfig,
        env,
        out_dir: Path,
        config_yaml: str,
        run_name: str,
        ids: list[int] | None = None,
        episodes: int | None = None,
    ):
        # deferred: Rerun and the protobuf schemas load only when a run records, not with every stage
        from esparkour.recording.mcap_log import McapLog
        from esparkour.recording.rerun_log import RerunLog

        self.cfg, self.env, self.episode_limit = cfg, env, episodes
        types = [env.layout.types[c] for c in env.curriculum.col]
        self.ids = ids if ids is not None else pick_robots(types, cfg.robots)
        if not self.ids:
            raise ValueError("RolloutRecorder needs at least one robot to record (record.robots >= 1)")
        self.rng = np.random.default_rng(0)
        out_dir = Path(out_dir) / "recordings"
        out_dir.mkdir(parents=True, exist_ok=True)
        sensors = env.sensors
        cameras = [name for name in ("depth", "events") if sensors is not None and getattr(sensors.cfg, name)]
        self.logs: dict[int, list] = {}
        self.paths: list[Path] = []
        self.steps = 0
        self.episodes = {i: 0 for i in self.ids}
        for i in self.ids:
            scene = robot_scene(env.model, env.layout, env.origin[i])
            stem = f"{types[i]}-robot{i}"
            logs = []
            if cfg.mcap:
                path = unique_path(out_dir / f"{stem}.mcap")
                logs.append(
                    McapLog(
                        path,
                        scene,
                        config_yaml,
                        {"run": run_name, "robot": str(i), "terrain": types[i]},
                        cfg.flush_every,
                    )
                )
                self.paths.append(path)
            if cfg.rerun:
                path = unique_path(out_dir / f"{stem}.rrd")
                logs.append(RerunLog(path, scene, f"{run_name}-robot{i}", cfg.flush_every, cameras))
                self.paths.append(path)
            self.logs[i] = logs
        self.scene_bodies = scene.body_ids

    def __call__(self, actions: np.ndarray, reward: np.ndarray, extras: dict) -> None:
        """Record the step the env just took (an env step hook)."""
        env = self.env
        t = self.steps * env.dt
        self.steps += 1
        sensors = env.sensors
        frame = sensors is not None and sensors.new_frame
        ends = episode_ends(extras)
        terms = env.last_reward_terms
        due = (self.steps - 1) % max(1, self.cfg.every_steps) == 0 or frame
        for i, logs in list(self.logs.items()):
            end = ends.get(i)
            if not (due or end is not None):
                continue
            state = end["state"] if end is not None else self._live_state(i)
            bodies = self.scene_bodies
            step = Step(
                time_s=t,
                body_pos=state["xpos"][bodies],
                body_quat=state["xquat"][bodies],
                joint_pos=state["qpos"][7:].copy(),
                joint_vel=state["qvel"][6:].copy(),
                torque=state["torques"].copy(),
                action=actions[i].copy(),
                target=state["ctrl"].copy(),
                reward=float(reward[i]),
                reward_terms={k: float(v[i]) for k, v in terms.items()},
                terrain_level=end["level"] if end is not None else int(env.curriculum.level[i]),
            )
            if frame and end is None:  # an ended robot's frame is already the next episode's first
                window = sensors.cfg.event_camera.window_s
                if sensors.cfg.depth:
                    step.depth = sensors.depth_frame[i]
                if sensors.cfg.events:
                    step.events = sensors.event_frame[i]
                    step.event_list = event_list(step.events, t - window, window, self.rng)
                    step.extra["window_start_s"] = t - window
            if end is not None:
                step.episode_end = {"episode": self.episodes[i], **end["summary"]}
                self.episodes[i] += 1
            for log in logs:
                log.write(step)
            if self.episode_limit is not None and self.episodes[i] >= self.episode_limit:
                for log in self.logs.pop(i):
                    log.close()

    def _live_state(self, i: int) -> dict[str, np.ndarray]:
        """Robot ``i``'s bodies, joints, targets and torques as they are now (views into the env)."""
        env = self.env
        return {
            "xpos": env.xpos[i],
            "xquat": env.xquat[i],
            "qpos": env.physics.qpos[i],
            "qvel": env.physics.qvel[i],
            "ctrl": env.physics.ctrl[i],
            "torques": env.torques[i],
        }

    def close(self) -> None:
        for logs in self.logs.values():
            for log in logs:
                log.close()
        self.logs.clear()


def episode_ends(extras: dict) -> dict[int, dict]:
    """Robot id -> the episode it just ended: its outcome (``summary``), level and the state it ended in (the env's
    ``final_state``: the env has reset the robot before its step hooks run)."""
    end, final = extras.get("episode_end"), extras.get("final_state")
    if end is None:
        return {}
    ends = {}
    for k, i in enumerate(end["ids"]):
        outcome = "success" if end["success"][k] else ("fall" if end["fall"][k] else "time_out")
        summary = {
            "outcome": outcome,
            "goals_reached": int(end["goals_reached"][k]),
            "distance_m": float(end["distance_m"][k]),
            "motor_energy_j": float(end["motor_energy_j"][k]),
            "length_s": float(end["length_s"][k]),
        }
        state = {name: values[k] for name, values in final.items() if name != "ids"}
        ends[int(i)] = {"summary": summary, "level": int(end["level"][k]), "state": state}
    return ends


@contextmanager
def sampled_recording(cfg, env, out_dir: Path, stage: str, steps_per_iteration: int, first_iteration: int):
    """While training: record sampled rollouts when ``cfg.record`` asks for it; files closed on exit."""
    recorder = None
    if is_recording(cfg.record):
        recorder = SampledRecorder(
            OmegaConf.to_object(cfg.record),
            env,
            out_dir,
            OmegaConf.to_yaml(cfg),
            stage,
            steps_per_iteration,
            first_iteration,
        )
        env.step_hooks.append(recorder)
    try:
        yield recorder
    finally:
        if recorder is not None:
            recorder.close()


class SampledRecorder:
    """Training's recorder: every ``every_iterations`` iterations, record ``steps`` steps, then close the files."""

    def __init__(
        self,
        cfg: RecordConfig,
        env,
        out_dir: Path,
        config_yaml: str,
        run_name: str,
        steps_per_iteration: int,
        first_iteration: int = 0,
    ):
        self.cfg, self.env, self.out_dir, self.config_yaml, self.run_name = cfg, env, out_dir, config_yaml, run_name
        self.steps_per_iteration = steps_per_iteration
        self.count = first_iteration * steps_per_iteration
        self.active: RolloutRecorder | None = None
        self.recorded = 0

    def __call__(self, actions: np.ndarray, reward: np.ndarray, extras: dict) -> None:
        iteration, offset = divmod(self.count, self.steps_per_iteration)
        self.count += 1
        if self.active is None and offset == 0 and iteration % self.cfg.every_iterations == 0:
            self.active = RolloutRecorder(
                self.cfg, self.env, self.out_dir, self.config_yaml, f"{self.run_name}-it{iteration}"
            )
            self.recorded = 0
        if self.active is not None:
            self.active(actions, reward, extras)
            self.recorded += 1
            if self.recorded >= self.cfg.steps:
                self.close()

    def close(self) -> None:
        if self.active is not None:
            self.active.close()
            self.active = None
