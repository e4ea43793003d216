"""Teacher -> student distillation: a warm-up where the teacher acts, then DAgger with a mixing schedule.

Each iteration runs ``num_steps_per_env`` policy steps of every env with the student's graph kept
(truncated BPTT through the GRU over that window), then one optimiser step on
L = MSE(actions) + yaw_weight * MSE(yaw) + scan_weight * MSE(latent, scandots) against the
teacher's labels (the paper's L_action and L_yaw, plus the scandot estimate the actor relies on).
The action labels are the teacher's actions clipped as the env clips them.

Who acts is drawn per robot and step: the teacher with probability beta, else the student; beta is
1 during warm-up, then falls linearly to 0 over ``mixing_iterations``. The recurrent state is reset
at episode ends exactly as in evaluation (``policies.student_policy.StudentPolicy``).

Why ``actor_updates``: a spiking actor needs thousands of optimiser steps to copy the teacher
closely enough to walk, but one end-to-end step costs about 1.5 s, nearly all of it the spiking
encoder. With a scandot latent the actor's input is the teacher's own observation, so after the
end-to-end step the actor takes ``actor_updates`` cheap steps on teacher observations and labels
from the last ``actor_buffer`` iterations (dataset aggregation, as DAgger's name says). With
``actor_own_inputs`` each step also fits the same labels from what the student itself saw then, its
estimated yaw and scandots: the actor learns to act on the estimates it will be given, errors and all.
``actor_teacher_inputs=false`` drops the teacher's observation from those steps, so they fit the estimates alone.
Phase A (``algorithms.actor_pretraining``, run by the stage) gives the actor most of its steps before this, on
robots without a camera.

Why ``vision_updates``: one window of 32 robots holds only about 160 camera frames, and they are
alike, so the encoder learned almost nothing of the terrain in a thousand iterations (scandot MSE
stuck near the scandots' own variance). Fitted offline to frames drawn at random, the same encoder
learns them. So every camera frame is also kept, with the GRU state it arrived in, and after each
end-to-end step the encoder, GRU and head take ``vision_updates`` steps of ``vision_batch`` frames
drawn from the last ``vision_buffer`` iterations' frames, on the scandot and yaw losses.

The scan memory (``policies.scan_memory``, on by default) carries the 91 of the 132 scandots that lie out of the
camera's view (``ground_in_view``) geometrically; the losses are on the estimate the actor sees, the memory's.

Why phase 0 (``pretrain_frames``, ``DAgger.phase_0``, ``algorithms.frame_stream``): even with the replay,
the in-view estimates stayed weak and the spiking encoder barely fired. Fitting the encoder offline to 32000
teacher-driven frames before warm-up cut the early on-policy scan loss by a third (same teacher and seed), and
gave the first student that clears obstacles (session 8).

Why ``scan_raised_weight``: the scandot MSE is mostly the pits', since gap and parkour scandots vary 10-20 times more
than hurdle scandots, so the encoder learned pits and barely hurdles. It weighs, within each frame, the scandots of
raised ground (``algorithms.raised_weight``), so that hurdle bars count without lifting the flat ground around them.

Why ``end_to_end`` is off by default: with a scandot latent the estimates have their own targets,
and letting the action loss reach the encoder and GRU through them only pulls them off those targets
(depth_ann's on-policy scan loss over its first 60 iterations: 0.020-0.027 without, 0.024-0.032
with). The paper's free latent (``student.scan_weight=0``) needs ``end_to_end=true``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from esparkour.algorithms.config import DistillConfig, check_distillable
from esparkour.algorithms.frame_stream import StreamedPhase0, StreamSettings
from esparkour.algorithms.raised_weight import raised_weighted_mse, scan_class_loss
from esparkour.algorithms.replay import BITS, ReplayBuffer
from esparkour.algorithms.vision_pretraining import mirror_permutation
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.student import YAW_SLICE, Student
from esparkour.policies.student_policy import (
    StudentPolicy,
    estimate_errors,
    latent_holds_scandots,
    scandots_in_view,
    vision_group,
)


def training_errors(
    student: Student,
    state: dict,
    heading: torch.Tensor,
    yaw: torch.Tensor,
    scandots: torch.Tensor | None,
    cfg: DistillConfig,
) -> dict[str, torch.Tensor]:
    """``estimate_errors`` and, with a ``scan_raised_weight`` other than 1, ``scandot_loss``: the scandots' error with
    raised ground weighed so (``algorithms.raised_weight``), which the scan loss then is; ``scandot_mse`` stays
    plain."""
    errors = estimate_errors(student, state, heading, yaw, scandots)
    if scandots is not None and cfg.scan_raised_weight != 1.0:
        squared = (student.scan(state) - scandots) ** 2
        errors["scandot_loss"] = raised_weighted_mse(squared, scandots, cfg.scan_raised_weight, cfg.scan_raised_height)
    return errors


def estimate_loss(student: Student, errors: dict[str, torch.Tensor]) -> torch.Tensor:
    """yaw_weight * L_yaw (+ scan_weight * L_scan where the errors hold the scandots: ``scandot_loss`` where there is
    one, else ``scandot_mse``): the estimates' share of the loss."""
    loss = student.cfg.yaw_weight * errors["yaw_mse"].mean()
    if "scandot_mse" in errors:
        loss = loss + student.cfg.scan_weight * errors.get("scandot_loss", errors["scandot_mse"]).mean()
    return loss


def scan_class_term(student: Student, state: dict, scandots: torch.Tensor, cfg: DistillConfig) -> torch.Tensor:
    """``scan_weight`` x the answer head's loss on a frame's scandots in view (``scan_class_loss``), its mean over
    robots; 0 for a student without the head. Only where ``state`` has just seen the frame whose truth ``scandots``
    (B, K) are: the robot moves up to 0.1 m between frames, most of a row."""
    if not student.cfg.scan_raised_class:
        return torch.zeros(())
    view = student.scan_in_view
    logits, values = student.answers(state)
    per_frame = scan_class_loss(
        logits[:, view],
        values[:, view],
        scandots[:, view],
        cfg.scan_raised_weight,
        cfg.scan_raised_height,
        cfg.raised_class_weight,
    )
    return student.cfg.scan_weight * per_frame.mean()


def teacher_share(iteration: int, warmup: int, mixing: int) -> float:
    """Probability that the teacher acts (beta): 1 for ``warmup`` iterations, then falling linearly to 0 over
    ``mixing``."""
    if iteration < warmup:
        return 1.0
    return max(0.0, 1.0 - (iteration - warmup) / max(1, mixing))


def mix_actions(
    rng: np.random.Generator, beta: float, teacher: torch.Tensor, student: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Who acts, drawn per robot: the teacher with probability ``beta``, else the student. Returns the executed actions
    and which robots the teacher drove."""
    teacher_acts = torch.from_numpy(rng.random(len(teacher)) < beta)
    return torch.where(teacher_acts[:, None], teacher, student.detach()), teacher_acts


def adam_steps(state: dict) -> int:
    """The most steps any parameter has taken in an Adam ``state_dict`` (0 for a fresh one): what a resumed run
    reports, to be checked against the checkpoint it continued."""
    return max((int(s["step"]) for s in state["state"].values()), default=0)


def curriculum_state(env) -> dict[str, list[int]]:
    """Each robot's level and track, as a checkpoint keeps them."""
    return {"level": env.curriculum.level.tolist(), "col": env.curriculum.col.tolist()}


def restore_curriculum(env, level: list[int] | None, col: list[int] | None = None) -> None:
    """Put each robot back on its saved level (and track, where saved) and respawn it there, so that a resumed run's
    robots go on where they were instead of where the run began. Only where the robots are as many and the
    curriculum moves them (``active``, or ``resampling`` at episode ends): a frozen one keeps the levels its config
    drew. The next episode ends draw from the current config, which may differ from the saved run's."""
    curriculum = env.curriculum
    if level is None or len(level) != env.num_envs or not (curriculum.active or curriculum.resampling):
        return
    curriculum.level[:] = level
    if col is not None:
        curriculum.col[:] = col
    env.reset()


def optimiser_step(optimizer: torch.optim.Optimizer, loss: torch.Tensor, parameters, max_grad_norm: float) -> None:
    """One clipped step on ``loss``; parameters without a gradient keep their Adam state untouched."""
    parameters = list(parameters)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    nn.utils.clip_grad_norm_(parameters, max_grad_norm)
    optimizer.step()


class DAgger:
    def __init__(self, env, teacher: nn.Module, student: Student, cfg: DistillConfig, seed: int = 0):
        self.env, self.teacher, self.student, self.cfg = env, teacher, student, cfg
        self.optimizer = torch.optim.Adam(student.parameters(), lr=cfg.learning_rate)
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)
        check_distillable(cfg, student.cfg)
        self.policy = StudentPolicy(student, env, detach_estimates=not cfg.end_to_end)
        self.obs = env.get_observations()
        if vision_group(student) not in self.obs.keys():
            raise ValueError(
                f"the student sees {vision_group(student)!r} frames but the env makes none "
                f"(sensors.{vision_group(student)}=false)"
            )
        self.iteration = 0
        self.action_clip = env.robot_cfg.action_clip
        if (student.cfg.scan_weight > 0 or cfg.actor_updates > 0) and not latent_holds_scandots(student, env):
            raise ValueError(
                f"student.latent_dim={student.cfg.latent_dim} but the teacher sees {len(env.scan_pattern)} scandots: "
                f"scan_weight > 0 or distill.actor_updates > 0 need them equal"
            )
        n, steps = env.num_envs, cfg.num_steps_per_env
        self.actor_memory = (
            ReplayBuffer(
                cfg.actor_buffer * steps * n,
                {
                    "obs": ((int(self.obs["policy"].shape[1]),), torch.float32),
                    "own": ((PROPRIO_DIM + student.cfg.latent_dim,), torch.float32),
                    "label": ((env.num_actions,), torch.float32),
                },
                self.generator,
            )
            if cfg.actor_updates > 0
            else None
        )
        frames_per_iteration = -(-steps // env.sensors.cfg.camera.period_steps) * n
        self.vision_memory = (
            ReplayBuffer(
                cfg.vision_buffer * frames_per_iteration,
                {
                    "frame": (
                        (int(self.obs[vision_group(student)].shape[1]),),
                        BITS if env.sensors.cfg.binary(vision_group(student)) else torch.float16,
                    ),
                    "proprio": ((PROPRIO_DIM,), torch.float32),
                    "heading": ((1,), torch.float32),
                    "h": ((student.cfg.hidden,), torch.float32),
                    "scandots": ((len(env.scan_pattern),), torch.float32),
                    "yaw": ((2,), torch.float32),
                },
                self.generator,
            )
            if cfg.vision_updates > 0
            else None
        )

    def stream_settings(self) -> StreamSettings:
        c = self.cfg
        return StreamSettings(
            frames=c.pretrain_frames,
            reuse=c.pretrain_reuse,
            ring=c.pretrain_ring,
            batch=c.vision_batch,
            learning_rate=c.pretrain_learning_rate,
            firing_rate=c.pretrain_firing_rate,
            report_every=c.pretrain_report_every,
            milestones=tuple(c.pretrain_milestones),
            save_minutes=c.pretrain_save_minutes,
            raised_weight=c.scan_raised_weight,
            raised_height=c.scan_raised_height,
            depth_weight=c.pretrain_depth_weight,
        )

    def phase_0(self, holdout: dict) -> StreamedPhase0:
        """Phase 0 for this student on this env's teacher-driven frames, its fit held out on ``holdout``
        (``vision_pretraining.collect_frames`` on a terrain of their own); ``run`` it, then DAgger starts from the new
        observations (``observe_env``)."""
        in_view = scandots_in_view(self.env)
        mirror = mirror_permutation(self.env.scan_pattern[in_view]) if self.cfg.pretrain_mirror else None
        return StreamedPhase0(
            self.student,
            self.teacher,
            self.env,
            vision_group(self.student),
            in_view,
            self.stream_settings(),
            holdout,
            self.generator,
            self.rng,
            mirror,
            self.env.type_names,
        )

    def observe_env(self) -> None:
        """Take the env's observations anew: after phase 0 drove it, or a resume respawned its robots."""
        self.obs = self.env.get_observations()

    def beta(self, iteration: int) -> float:
        """Probability that the teacher acts."""
        return teacher_share(iteration, self.cfg.warmup_iterations, self.cfg.mixing_iterations)

    def step(self) -> dict[str, float]:
        """One iteration: collect with mixing, then one update. Returns its metrics."""
        beta = self.beta(self.iteration)
        n = self.env.num_envs
        weights = self.student.cfg
        action_loss = yaw_loss = scan_loss = scan_variance = 0.0
        teacher_acted = 0
        loss = torch.zeros(())
        self.student.train()
        for _ in range(self.cfg.num_steps_per_env):
            obs = self.obs
            teacher_obs = obs["policy"]  # what the student learns to see; the teacher acts on it
            scandots = teacher_obs[:, PROPRIO_DIM:]
            with torch.no_grad():
                target = self.teacher(obs).clamp(-self.action_clip, self.action_clip)
            student_action = self.policy(obs)
            if self.policy.state_before_frame is not None:  # a frame seen now, against its own truth
                loss = loss + scan_class_term(self.student, self.policy.state, scandots, self.cfg)
            if self.actor_memory is not None:
                self.actor_memory.add(obs=teacher_obs, own=self.policy.actor_input, label=target)
            if self.vision_memory is not None and self.policy.state_before_frame is not None:
                self.vision_memory.add(
                    frame=self.policy.frame,
                    proprio=teacher_obs[:, :PROPRIO_DIM],
                    heading=obs["heading"],
                    h=self.policy.state_before_frame,
                    scandots=scandots,
                    yaw=teacher_obs[:, YAW_SLICE],
                )
            state = self.policy.state
            l_act = torch.mean((student_action - target) ** 2)
            errors = training_errors(
                self.student,
                state,
                obs["heading"],
                teacher_obs[:, YAW_SLICE],
                scandots if weights.scan_weight > 0 else None,
                self.cfg,
            )
            loss = loss + l_act + estimate_loss(self.student, errors)
            action_loss += l_act.item()
            yaw_loss += errors["yaw_mse"].mean().item()
            scan_loss += errors["scandot_mse"].mean().item() if "scandot_mse" in errors else 0.0
            scan_variance += (
                ((scandots - scandots.mean(0)) ** 2).mean().item()
            )  # the scan loss of the best constant guess
            executed, teacher_acts = mix_actions(self.rng, beta, target, student_action)
            teacher_acted += int(teacher_acts.sum())
            self.last_executed = (executed, target, student_action.detach(), teacher_acts)
            self.obs, rewards, dones, extras = self.env.step(executed)
            self.policy.after_step(executed, rewards, extras)
        self._optimise(loss / self.cfg.num_steps_per_env)
        self.policy.state = Student.detach_state(self.policy.state)
        actor_loss = sum(self._actor_update() for _ in range(self.cfg.actor_updates)) / max(1, self.cfg.actor_updates)
        vision_loss = sum(self._vision_update() for _ in range(self.cfg.vision_updates)) / max(
            1, self.cfg.vision_updates
        )
        self.iteration += 1
        steps = self.cfg.num_steps_per_env
        return {
            "beta": beta,
            "action_loss": action_loss / steps,
            "yaw_loss": yaw_loss / steps,
            "scan_loss": scan_loss / steps,
            "scan_variance": scan_variance / steps,
            "actor_loss": actor_loss,
            "vision_loss": vision_loss,
            "teacher_fraction": teacher_acted / (steps * n),
        }

    def _optimise(self, loss: torch.Tensor) -> None:
        optimiser_step(self.optimizer, loss, self.student.parameters(), self.cfg.max_grad_norm)

    def _actor_update(self) -> float:
        """One actor-only step on a window-sized batch of buffered teacher observations (teacher yaw and scandots)
        (``actor_teacher_inputs``) and, with ``actor_own_inputs``, the student's own estimates at those steps, against
        the teacher's labels."""
        batch = self.actor_memory.sample(self.cfg.num_steps_per_env * self.env.num_envs)
        inputs = [batch["obs"]] * self.cfg.actor_teacher_inputs + [batch["own"]] * self.cfg.actor_own_inputs
        actions = self.student.actor_on(torch.cat(inputs)).reshape(len(inputs), *batch["label"].shape)
        loss = torch.mean((actions - batch["label"]) ** 2)
        self._optimise(loss)
        return loss.item()

    def _vision_update(self) -> float:
        """One encoder + GRU step on a batch of buffered frames, each from the GRU state it arrived in, against the
        scandots and yaw at that frame."""
        frames, weights = self.vision_memory.sample(self.cfg.vision_batch), self.student.cfg
        seen = self.student.see(frames["frame"], frames["proprio"], frames["heading"], {"h": frames["h"][None]})
        errors = training_errors(
            self.student,
            seen,
            frames["heading"],
            frames["yaw"],
            frames["scandots"] if weights.scan_weight > 0 else None,
            self.cfg,
        )
        loss = estimate_loss(self.student, errors) + scan_class_term(self.student, seen, frames["scandots"], self.cfg)
        self._optimise(loss)
        return loss.item()
