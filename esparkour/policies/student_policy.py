"""A distilled student at work in an env: the policy that drives it, and the world evaluate builds for a loaded one.

``StudentPolicy`` runs a ``Student`` as every rollout does (distillation's, evaluate's, the energy report's and the
diagnostics'): it feeds each camera frame to the network, moves the scan memory with the odometry every step and
resets the recurrent state at episode ends. ``drive_student`` builds evaluate's world for a checkpoint and the policy
that drives it there.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from omegaconf import DictConfig, open_dict

from esparkour.envs.config import STUDENT_REFUSAL
from esparkour.envs.factory import evaluation_config, make_env
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.config import ORACLES
from esparkour.policies.student import YAW_SLICE, Student, wrap
from esparkour.sensors.camera import ground_in_view

ESTIMATE_ERRORS = ("yaw_mse", "scandot_mse", "scandot_mse_unseen")  # the names of ``estimate_errors``' entries


def vision_group(student: Student) -> str:
    return student.cfg.input  # "events" or "depth": the env observation group the student sees


def latent_holds_scandots(student: Student, env) -> bool:
    """Whether the student's latent has one entry per scandot the teacher sees (its layout is then the teacher's)."""
    return student.cfg.latent_dim == len(env.scan_pattern)


def scandots_in_view(env) -> np.ndarray:
    """(K,) which of the env's scandots its camera sees at the nominal pose (``sensors.camera.ground_in_view``)."""
    return ground_in_view(env.sensors.cfg.camera, env.scan_pattern, env.robot_cfg.spawn_height)


def estimate_errors(
    student: Student,
    state: dict,
    heading: torch.Tensor,
    yaw: torch.Tensor,
    scandots: torch.Tensor | None,
    unseen: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    """Per robot, the mean squared error of the yaw estimate against ``yaw`` (and of the scandot estimate against
    ``scandots``, unless None; and over the scandots out of the camera's view, where ``unseen`` marks them) over its
    entries: the distillation losses and evaluate's error columns."""
    error = student.yaw(state, heading) - yaw
    if student.cfg.goal_bearing:  # both angles lie in (-pi, pi]: 3.1 and -3.1 are 0.08 apart, not 6.2
        error = wrap(error)
    errors = {"yaw_mse": (error**2).mean(1)}
    if scandots is not None:
        squared = (student.scan(state) - scandots) ** 2
        errors["scandot_mse"] = squared.mean(1)
        if unseen is not None:
            errors["scandot_mse_unseen"] = squared[:, unseen].mean(1)
    return errors


class StudentPolicy:
    """The student as a rollout runs it: call with observations, reset memory at episode ends (a step hook).

    ``oracle`` is a diagnostic that tells which of the student's estimates fails it: ``yaw`` hands the
    actor the privileged yaw instead of the predicted one, ``yaw_scandots`` the scandots as well (the
    actor alone on the teacher's observation). ``yaw_view_scandots`` hands it the privileged yaw and has the scan memory
    store the true scandots in view at each frame: the actor then sees what the memory makes of a perfect in-view
    estimate, so what it loses against ``yaw_scandots`` is the memory's. ``track_axis`` is no oracle but a baseline for
    the yaw estimate: it hands the actor the yaw towards goals straight down the track (the heading's negative, both
    entries), which needs no vision. Training always uses ``none``.

    ``track_errors`` keeps, per robot and episode, the mean squared error of the yaw estimate and (for a
    scandot latent) of the scandot estimate against the privileged truth, and hands them out with the
    episode's outcome (``yaw_mse``, ``scandot_mse`` in ``extras["episode_end"]``): where the estimates fail. Its
    ``scandot_mse_unseen`` covers only the scandots out of the camera's view at the nominal pose (under and behind
    the robot: 91 of the 132), which the student knows only from memory.

    ``detach_estimates`` hands the actor its estimated yaw and latent without their graph, so a loss on
    the actions trains the actor alone (DAgger with ``end_to_end=false``).

    ``actor`` (a diagnostic, ``evaluate.student_actor=teacher``) acts in the student's actor's place on the same
    input, [proprio with yaw | latent], the teacher's layout: handed the teacher's actor, it tells whether the
    student's estimates or its actor's copy of the teacher loses an obstacle.
    """

    def __init__(
        self,
        student: Student,
        env,
        oracle: str = "none",
        track_errors: bool = False,
        detach_estimates: bool = False,
        actor: Callable[[torch.Tensor], torch.Tensor] | None = None,
    ):
        if oracle not in ORACLES:
            raise ValueError(f"evaluate.student_oracle={oracle!r}; choose from {ORACLES}")
        if env.scan_noise.cfg.enabled:
            raise ValueError(STUDENT_REFUSAL)
        if oracle in ("yaw_scandots", "yaw_view_scandots") and not latent_holds_scandots(student, env):
            raise ValueError(f"evaluate.student_oracle={oracle} needs a student whose latent estimates the scandots")
        if oracle == "yaw_view_scandots" and not student.cfg.scan_memory:
            raise ValueError(
                "evaluate.student_oracle=yaw_view_scandots needs a student with a scan memory "
                "(student.scan_memory=true)"
            )
        self.student, self.env, self.oracle, self.detach_estimates = student, env, oracle, detach_estimates
        self.actor = actor or student.actor_on
        in_view = scandots_in_view(env)
        if student.cfg.scan_memory:
            student.set_scan_geometry(env.scan_pattern, in_view)
        self.state = student.initial_state(env.num_envs)
        self.fresh = True
        self.state_before_frame: torch.Tensor | None = (
            None  # the GRU state the last frame arrived in, if this call saw one
        )
        self.frame: torch.Tensor | None = None  # the camera frame the encoder saw then
        self.actor_input: torch.Tensor | None = None  # what the actor saw on the last call (oracle none)
        names = ESTIMATE_ERRORS if latent_holds_scandots(student, env) else ESTIMATE_ERRORS[:1]
        self.error_sums = {k: np.zeros(env.num_envs) for k in names} if track_errors else {}
        self.unseen = torch.from_numpy(~in_view) if "scandot_mse_unseen" in self.error_sums else None
        self.error_steps = np.zeros(env.num_envs)

    def __call__(self, obs) -> torch.Tensor:
        proprio, heading = obs["policy"][:, :PROPRIO_DIM], obs["heading"]
        self.state_before_frame = None
        self.state = self.student.move(self.state, obs["odometry"] * self.env.dt, heading)
        if self.fresh:
            self.state_before_frame = self.state["h"][0].detach()
            stored = obs["policy"][:, PROPRIO_DIM:] if self.oracle == "yaw_view_scandots" else None
            self.frame = obs[vision_group(self.student)]
            self.state = self.student.see(self.frame, proprio, heading, self.state, stored)
        if self.error_sums:
            self._track_errors(obs)
        if self.oracle == "none":
            self.actor_input = self.student.actor_input(proprio, heading, self.state)
            if self.detach_estimates:
                self.actor_input = self.actor_input.detach()
            return self.actor(self.actor_input)
        latent = obs["policy"][:, PROPRIO_DIM:] if self.oracle == "yaw_scandots" else self.student.scan(self.state)
        if self.oracle == "track_axis":
            proprio = proprio.clone()
            proprio[:, YAW_SLICE] = wrap(-heading)
        return self.actor(torch.cat([proprio, latent], 1))  # otherwise proprio still holds the privileged yaw

    def _track_errors(self, obs) -> None:
        with torch.no_grad():
            truth = obs["policy"]
            errors = estimate_errors(
                self.student,
                self.state,
                obs["heading"],
                truth[:, YAW_SLICE],
                truth[:, PROPRIO_DIM:] if "scandot_mse" in self.error_sums else None,
                self.unseen,
            )
        for name, error in errors.items():
            self.error_sums[name] += error.numpy()
        self.error_steps += 1

    def after_step(self, actions, rewards, extras) -> None:
        self.fresh = self.env.sensors.new_frame
        end = extras.get("episode_end")
        if end is not None:
            ids = end["ids"]
            for name, sums in self.error_sums.items():
                end[name] = sums[ids] / np.maximum(self.error_steps[ids], 1)
                sums[ids] = 0.0
            self.error_steps[ids] = 0
            done = torch.zeros(self.env.num_envs, dtype=torch.bool)
            done[torch.as_tensor(ids)] = True
            self.state = Student.reset_state(self.state, done)


def student_sensors(cfg: DictConfig) -> DictConfig:
    """The stage config with exactly the sensor its student sees turned on."""
    cfg = cfg.copy()
    with open_dict(cfg):
        cfg.sensors.events = cfg.student.input == "events"
        cfg.sensors.depth = cfg.student.input == "depth"
        cfg.sensors.event_bins = int(cfg.timestep) if cfg.student.input_coding == "time_bins" else 0
    return cfg


def as_distilled(cfg: DictConfig, payload: dict) -> DictConfig:
    """The stage config with a loaded student's own keys and T (its T decides its input coding), and its sensor on."""
    cfg = cfg.copy()
    for key, value in payload["infos"]["student"].items():
        cfg.student[key] = value
    cfg.timestep = int(payload["infos"]["timestep"])
    return student_sensors(cfg)


def drive_student(cfg: DictConfig, student: Student, payload: dict, num_envs: int, oracle: str = "none") -> tuple:
    """Evaluate's world for a loaded student (``cfg`` with the student's own keys and sensor) and the student driving
    it, its memory reset at every episode end: (env, policy)."""
    env = make_env(evaluation_config(as_distilled(cfg, payload)), num_envs=num_envs)
    policy = StudentPolicy(student, env, oracle=oracle)
    env.step_hooks.append(policy.after_step)
    return env, policy
