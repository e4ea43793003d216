"""Teacher -> student distillation: a warm-up where the teacher acts, then DAgger with a mixing schedule.

Each iteration runs ``num_steps_per_env`` policy steps of every env with the student's graph kept
(truncated BPTT through the GRU over that window), then one optimiser step on
L = MSE(actions) + yaw_weight * MSE(yaw) + scan_weight * MSE(latent, scandots) against the
teacher's labels (the paper's L_action and L_yaw, plus the scandot estimate the actor relies on).
The action labels are the teacher's actions clipped as the env clips them.

Who acts is drawn per robot and step: the teacher with probability beta, else the student; beta is
1 during warm-up, then falls linearly to 0 over ``mixing_iterations``. The recurrent state is reset
at episode ends exactly as in evaluation (``StudentPolicy``).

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

Why ``vision_sequence``: 91 of the 132 scandots lie under, behind and beside the robot, out of the
camera's view (``ground_in_view``), so the GRU must carry them from earlier frames. Replayed one frame
at a time from its stored state, the GRU learns to read that memory but not to write it. With
``vision_sequence`` > 1, frames are replayed in windows of that many consecutive frames of one robot:
the GRU starts from the state the first frame arrived in and is unrolled through the rest (reset where
the robot's episode ended), with the losses at every frame. Measured (900 iterations each, same seed
and 128 frames a step): windows of 4 and single frames gave the same on-policy scan loss, 0.50-0.55
of the scandots' variance once the student acts; windows of 8 at 64 frames a step (8 windows) were
unstable. So the default stays 1. The scan memory (``policies.scan_memory``, on by default) now carries
those scandots geometrically instead; the losses are on the estimate the actor sees, the memory's.

Why phase 0 (``pretrain_frames``, ``DAgger.phase_0``, ``algorithms.frame_stream``): even with the replay,
the in-view estimates stayed weak and the spiking encoder barely fired. Fitting the encoder offline to 32000
teacher-driven frames before warm-up cut the early on-policy scan loss by a third (same teacher and seed), and
gave the first student that clears obstacles (session 8).

Why ``scan_balance_cap``: the scandot MSE is mostly the pits', since gap and parkour scandots vary 10-20 times more than
hurdle scandots, so the encoder learned pits and barely hurdles. With a cap, each frame's scan error (phase 0's, the
on-policy step's and the replay's) weighs by how little its robot's terrain type varies (``algorithms.type_balance``).
Measured, it moved success from gaps to hurdles without raising the sum, so it is off by default.
``scan_raised_weight`` weighs instead, within each frame, the scandots of raised ground (``algorithms.raised_weight``),
so that hurdle bars count without lifting the flat ground around them.

Why ``end_to_end`` is off by default: with a scandot latent the estimates have their own targets,
and letting the action loss reach the encoder and GRU through them only pulls them off those targets
(depth_ann's on-policy scan loss over its first 60 iterations: 0.020-0.027 without, 0.024-0.032
with). The paper's free latent (``student.scan_weight=0``) needs ``end_to_end=true``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import List

import numpy as np
import torch
from tensordict import TensorDict
from torch import nn

from esparkour.algorithms.raised_weight import RAISED_HEIGHT, check_raised_weight, raised_weighted_mse, scan_class_loss
from esparkour.algorithms.replay import BITS, ReplayBuffer
from esparkour.algorithms.type_balance import TypeBalance, weighted_mean
from esparkour.algorithms.frame_stream import StreamedPhase0, StreamSettings
from esparkour.algorithms.vision_pretraining import mirror_permutation
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.envs.scan_noise import STUDENT_REFUSAL
from esparkour.policies.student import YAW_SLICE, Student, wrap
from esparkour.sensors.camera import ground_in_view


@dataclass
class DistillConfig:
    warmup_iterations: int = 100
    dagger_iterations: int = 900
    mixing_iterations: int = 300
    num_steps_per_env: int = 24  # truncated BPTT window (policy steps)
    learning_rate: float = 1.0e-3
    max_grad_norm: float = 1.0
    actor_updates: int = 8  # actor-only steps per iteration on buffered teacher observations (0: off)
    actor_buffer: int = 100  # iterations of teacher observations and labels those steps draw from
    actor_own_inputs: bool = True  # those steps also fit the labels from the student's own estimates
    actor_teacher_inputs: bool = True  # those steps fit the labels from the teacher's observation (false: own estimates alone)
    # > 0: in those steps a buffered step's error weighs 1 + this x its obstacle sway (``obstacle_sway``) over the batch's
    # mean sway, the weights then scaled to a mean of 1; 0: every step alike. Why: a bar shapes the teacher's actions on
    # a few steps of its approach, and the plain MSE over all steps let the actor under-react to the bars it estimates
    actor_obstacle_weight: float = 0.0
    # how an action misses its label, in the end-to-end step and the actor's steps: ``mse`` (the paper's L_action) or ``l1``.
    # Why l1: where the student cannot tell whether the teacher jumps now, the MSE-best action is the mean of jumping and
    # not, a half jump; the L1-best is each joint's median, the likelier of the two. Yet on two seeds its students
    # jumped no higher over level-3 bars and cleared fewer (535 and 525 points against 653; session 29)
    action_loss: str = "mse"
    vision_updates: int = 2  # encoder + GRU steps per iteration on buffered camera frames (0: off)
    vision_batch: int = 64  # frames per such step, in vision_batch / vision_sequence windows
    vision_buffer: int = 30  # iterations of camera frames they draw from
    vision_sequence: int = 1  # consecutive frames of one robot per replayed window (the GRU unrolled through them)
    # True: the action loss also trains the encoder and GRU through the estimated yaw and scandots (the
    # paper's, whose latent is free); False: the estimates learn from their own losses alone
    end_to_end: bool = False
    # > 0: every scan loss (phase 0, on-policy, replay) weighs a frame of terrain type t by V / max(V_t, V / cap), the
    # scandots' variance over all frames against over that type's (algorithms.type_balance), so hurdles count as much as
    # pits; 0: every frame alike (the plain MSE). At caps 2 and 10 it traded gaps for hurdles and lost overall (session 19)
    scan_balance_cap: float = 0.0
    # > 1: within each frame, a scandot whose truth lies scan_raised_height (m) or more above the nominal ground (a hurdle's
    # bar, a step up) weighs this much against 1 for the rest, in every scan loss (algorithms.raised_weight); 1: off
    scan_raised_weight: float = 1.0
    scan_raised_height: float = RAISED_HEIGHT
    # with scan_raised_weight > 1: a scandot the estimate reads raised weighs as much, though its truth is flat, so a
    # bar guessed where there is none costs as much as one missed (algorithms.raised_weight)
    scan_raised_on_estimate: bool = False
    # a student with ``scan_raised_class``: its raised-ground answers' cross-entropy weighs this against the squared error
    # of its values (``raised_weight.scan_class_loss``), which weighs as a scan loss does (``scan_weight``). Why small: the
    # cross-entropy of a frame is some 0.1-0.3, its scan MSE 0.005-0.04, and the GRU and encoder it shares must keep both
    raised_class_weight: float = 0.02
    # a student with ``scan_pit_class``: a scandot whose truth lies this far (m) or more below the nominal ground is a pit
    # (a gap's floor, 0.2-1 m deep; a level-3 step down, 0.22 m)
    scan_pit_depth: float = RAISED_HEIGHT
    save_interval: int = 20
    # model.pt is the mean of the checkpoints saved over this last fraction of the iterations (algorithms.weight_average;
    # 0: the last alone). On three 500-iteration runs the 6 of the last fifth (iterations 400-499) cleared 281, 256 and 228
    # points of level 3 (the five terrains' success %, summed) where the final checkpoints cleared 203, 181 and 159
    average_fraction: float = 0.0
    # phase 0 (algorithms.frame_stream): the teacher drives for this many fresh camera frames, and the encoder is fitted
    # to the scandots in view in them as they come, before warm-up (0: off). A checkpoint saved during phase 0 continues
    # it to this many frames; raised on a finished one (a pretrained.pt), it extends the fit on new frames
    pretrain_frames: int = 0
    pretrain_reuse: float = 2.0  # draws of each fresh frame, on average, while the ring holds it (1: each frame seen once)
    pretrain_ring: int = 131072  # frames the ring holds (5 kB each as time-bin bits: 661 MB)
    pretrain_holdout: int = 16384  # held-out frames, driven on a terrain of their own, for the curve of the fit
    pretrain_holdout_seed: int = 3000  # that terrain's seed: no training frame (terrain.seed) or test terrain comes from it
    pretrain_report_every: int = 50000  # fresh frames between held-out fits (pretrain.csv)
    pretrain_milestones: List[int] = field(default_factory=list)  # frame counts kept as pretrained_<frames>.pt
    pretrain_save_minutes: float = 5.0  # phase 0's checkpoint interval (latest.pt): what a kill may lose at most
    pretrain_learning_rate: float = 3.0e-3
    pretrain_firing_rate: float = 0.1  # a spiking encoder is first scaled to fire at this rate (snn.calibration; 0: not)
    pretrain_mirror: bool = False  # each batch flips half its frames left to right and swaps their scandots to match
    pretrain_cosine: bool = False  # the learning rate falls from pretrain_learning_rate to 0 along a cosine over the updates
    # phase A (algorithms.actor_pretraining): the actor alone, DAgger on the true observation of robots without a
    # camera, before phase 0 (0 iterations: off)
    actor_pretrain_iterations: int = 0
    actor_pretrain_envs: int = 256
    actor_pretrain_mixing: int = 40  # iterations over which the teacher's share falls from 1 to 0
    actor_pretrain_updates: int = 8
    actor_pretrain_batch: int = 2048
    actor_pretrain_buffer: int = 40  # iterations of observations and labels those updates draw from

    @property
    def iterations(self) -> int:
        return self.warmup_iterations + self.dagger_iterations


def vision_group(student: Student) -> str:
    return student.cfg.input  # "events" or "depth": the env observation group the student sees


def latent_holds_scandots(student: Student, env) -> bool:
    """Whether the student's latent has one entry per scandot the teacher sees (its layout is then the teacher's)."""
    return student.cfg.latent_dim == len(env.scan_pattern)


ESTIMATE_ERRORS = ("yaw_mse", "scandot_mse", "scandot_mse_unseen")  # the names of ``estimate_errors``' entries


def estimate_errors(student: Student, state: dict, heading: torch.Tensor, yaw: torch.Tensor,
                    scandots: torch.Tensor | None, unseen: torch.Tensor | None = None, raised_weight: float = 1.0,
                    raised_height: float = RAISED_HEIGHT, raised_on_estimate: bool = False) -> dict[str, torch.Tensor]:
    """Per robot, the mean squared error of the yaw estimate against ``yaw`` (and of the scandot estimate against
    ``scandots``, unless None; and over the scandots out of the camera's view, where ``unseen`` marks them) over its
    entries: the distillation losses and evaluate's error columns. With a ``raised_weight`` other than 1 the scandots'
    loss, ``scandot_loss``, weighs raised ground so (``algorithms.raised_weight``; with ``raised_on_estimate`` also where
    the estimate reads raised); ``scandot_mse`` stays plain."""
    error = student.yaw(state, heading) - yaw
    if student.cfg.goal_bearing:  # both angles lie in (-pi, pi]: 3.1 and -3.1 are 0.08 apart, not 6.2
        error = wrap(error)
    errors = {"yaw_mse": (error ** 2).mean(1)}
    if scandots is not None:
        estimate = student.scan(state)
        squared = (estimate - scandots) ** 2
        errors["scandot_mse"] = squared.mean(1)
        if raised_weight != 1.0:
            errors["scandot_loss"] = raised_weighted_mse(squared, scandots, raised_weight, raised_height,
                                                         estimate if raised_on_estimate else None)
        if unseen is not None:
            errors["scandot_mse_unseen"] = squared[:, unseen].mean(1)
    return errors


def estimate_loss(student: Student, errors: dict[str, torch.Tensor], scan_weights: torch.Tensor | None = None) -> torch.Tensor:
    """yaw_weight * L_yaw (+ scan_weight * L_scan where the errors hold the scandots: ``scandot_loss`` where there is one,
    else ``scandot_mse``, its mean over robots weighted by ``scan_weights`` where given: ``type_balance``): the
    estimates' share of the loss."""
    loss = student.cfg.yaw_weight * errors["yaw_mse"].mean()
    if "scandot_mse" in errors:
        loss = loss + student.cfg.scan_weight * weighted_mean(errors.get("scandot_loss", errors["scandot_mse"]), scan_weights)
    return loss


def scan_class_term(student: Student, state: dict, scandots: torch.Tensor, cfg: DistillConfig,
                    scan_weights: torch.Tensor | None = None) -> torch.Tensor:
    """``scan_weight`` x the answer heads' loss on a frame's scandots in view (``scan_class_loss``), its mean over
    robots weighted by ``scan_weights`` where given; 0 for a student without the head. Only where ``state`` has just
    seen the frame whose truth ``scandots`` (B, K) are: the robot moves up to 0.1 m between frames, most of a row."""
    if not student.cfg.scan_raised_class:
        return torch.zeros(())
    view = student.scan_in_view
    logits, values = student.answers(state)
    pit_depth = cfg.scan_pit_depth if student.cfg.scan_pit_class else None
    per_frame = scan_class_loss(logits[:, view], values[:, view], scandots[:, view], cfg.scan_raised_weight,
                                cfg.scan_raised_height, cfg.raised_class_weight, pit_depth)
    return student.cfg.scan_weight * weighted_mean(per_frame, scan_weights)


def scandots_in_view(env) -> np.ndarray:
    """(K,) which of the env's scandots its camera sees at the nominal pose (``sensors.camera.ground_in_view``)."""
    return ground_in_view(env.sensors.cfg.camera, env.scan_pattern, env.robot_cfg.spawn_height)


ORACLES = ("none", "yaw", "yaw_scandots", "yaw_view_scandots", "track_axis")


def teacher_share(iteration: int, warmup: int, mixing: int) -> float:
    """Probability that the teacher acts (beta): 1 for ``warmup`` iterations, then falling linearly to 0 over ``mixing``."""
    if iteration < warmup:
        return 1.0
    return max(0.0, 1.0 - (iteration - warmup) / max(1, mixing))


def policy_actions(actor: nn.Module, policy_obs: torch.Tensor) -> torch.Tensor:
    """A teacher actor's actions on a bare ``policy`` observation (B, 53 + K), not the env's: a student's estimates
    (``evaluate.student_actor=teacher``) or scandots flattened (``obstacle_sway``)."""
    return actor(TensorDict({"policy": policy_obs}, batch_size=[len(policy_obs)]))


def obstacle_sway(teacher: nn.Module, obs, actions: torch.Tensor, clip: float) -> torch.Tensor:
    """(B,) the mean squared change of the teacher's ``actions`` on ``obs`` when its scandots are flattened to each
    robot's median: how much the terrain ahead decides this step's action (large on a jump, about 0 on open ground)."""
    flat = obs["policy"].clone()
    flat[:, PROPRIO_DIM:] = flat[:, PROPRIO_DIM:].median(1, keepdim=True).values
    flattened = policy_actions(teacher, flat).clamp(-clip, clip)
    return ((flattened - actions) ** 2).mean(1)


def sway_weights(sway: torch.Tensor, weight: float) -> torch.Tensor:
    """(B,) 1 + ``weight`` x sway / its mean, scaled to a mean of 1, so the loss keeps its size."""
    raw = 1.0 + weight * sway / sway.mean().clamp_min(1e-12)
    return raw / raw.mean()


ACTION_LOSSES = ("mse", "l1")


def action_error(actions: torch.Tensor, labels: torch.Tensor, kind: str) -> torch.Tensor:
    """Elementwise miss of ``actions`` against the teacher's ``labels``: squared (``mse``) or absolute (``l1``)."""
    return (actions - labels) ** 2 if kind == "mse" else (actions - labels).abs()


def mix_actions(rng: np.random.Generator, beta: float, teacher: torch.Tensor, student: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Who acts, drawn per robot: the teacher with probability ``beta``, else the student. Returns the executed actions
    and which robots the teacher drove."""
    teacher_acts = torch.from_numpy(rng.random(len(teacher)) < beta)
    return torch.where(teacher_acts[:, None], teacher, student.detach()), teacher_acts


def optimiser_step(optimizer: torch.optim.Optimizer, loss: torch.Tensor, parameters, max_grad_norm: float) -> None:
    """One clipped step on ``loss``; parameters without a gradient keep their Adam state untouched."""
    parameters = list(parameters)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    nn.utils.clip_grad_norm_(parameters, max_grad_norm)
    optimizer.step()


class StudentPolicy:
    """The student as evaluation runs it: call with observations, reset memory at episode ends (a step hook).

    ``oracle`` is a diagnostic that tells which of the student's estimates fails it: ``yaw`` hands the
    actor the privileged yaw instead of the predicted one, ``yaw_scandots`` the scandots as well (the
    actor alone on the teacher's observation). ``yaw_view_scandots`` hands it the privileged yaw and has the scan memory
    store the true scandots in view at each frame: the actor then sees what the memory makes of a perfect in-view
    estimate, so what it loses against ``yaw_scandots`` is the memory's. ``track_axis`` is no oracle but a baseline for the yaw estimate: it
    hands the actor the yaw towards goals straight down the track (the heading's negative, both entries), which needs
    no vision. Training always uses ``none``.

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

    def __init__(self, student: Student, env, oracle: str = "none", track_errors: bool = False, detach_estimates: bool = False,
                 actor: Callable[[torch.Tensor], torch.Tensor] | None = None):
        if oracle not in ORACLES:
            raise ValueError(f"evaluate.student_oracle={oracle!r}; choose from {ORACLES}")
        if env.scan_noise.cfg.enabled:
            raise ValueError(STUDENT_REFUSAL)
        if oracle in ("yaw_scandots", "yaw_view_scandots") and not latent_holds_scandots(student, env):
            raise ValueError(f"evaluate.student_oracle={oracle} needs a student whose latent estimates the scandots")
        if oracle == "yaw_view_scandots" and not student.cfg.scan_memory:
            raise ValueError("evaluate.student_oracle=yaw_view_scandots needs a student with a scan memory (student.scan_memory=true)")
        self.student, self.env, self.oracle, self.detach_estimates = student, env, oracle, detach_estimates
        self.actor = actor or student.actor_on
        in_view = scandots_in_view(env)
        if student.cfg.scan_memory:
            student.set_scan_geometry(env.scan_pattern, in_view)
        self.state = student.initial_state(env.num_envs)
        self.fresh = True
        self.state_before_frame: torch.Tensor | None = None  # the GRU state the last frame arrived in, if this call saw one
        self.encoder_input: torch.Tensor | None = None  # what the encoder saw then (``Student.stack``)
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
            stored = self.student.privileged_target(obs["policy"])[:, PROPRIO_DIM:] if self.oracle == "yaw_view_scandots" else None
            self.encoder_input, self.state = self.student.stack(obs[vision_group(self.student)], self.state)
            self.state = self.student.see(self.encoder_input, proprio, heading, self.state, stored)
        if self.error_sums:
            self._track_errors(obs)
        if self.oracle == "none":
            self.actor_input = self.student.actor_input(proprio, heading, self.state)
            if self.detach_estimates:
                self.actor_input = self.actor_input.detach()
            return self.actor(self.actor_input)
        latent = self.student.privileged_target(obs["policy"])[:, PROPRIO_DIM:] if self.oracle == "yaw_scandots" else self.student.scan(self.state)
        if self.oracle == "track_axis":
            proprio = proprio.clone()
            proprio[:, YAW_SLICE] = wrap(-heading)
        return self.actor(torch.cat([proprio, latent], 1))  # otherwise proprio still holds the privileged yaw

    def _track_errors(self, obs) -> None:
        with torch.no_grad():
            truth = self.student.privileged_target(obs["policy"])
            errors = estimate_errors(self.student, self.state, obs["heading"], truth[:, YAW_SLICE],
                                     truth[:, PROPRIO_DIM:] if "scandot_mse" in self.error_sums else None, self.unseen)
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


class DAgger:
    def __init__(self, env, teacher: nn.Module, student: Student, cfg: DistillConfig, seed: int = 0):
        self.env, self.teacher, self.student, self.cfg = env, teacher, student, cfg
        self.optimizer = torch.optim.Adam(student.parameters(), lr=cfg.learning_rate)
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)
        if not cfg.end_to_end and student.cfg.scan_weight <= 0:
            raise ValueError("distill.end_to_end=false needs student.scan_weight > 0: a free latent learns only through the action loss")
        self.policy = StudentPolicy(student, env, detach_estimates=not cfg.end_to_end)
        self.obs = env.get_observations()
        if vision_group(student) not in self.obs.keys():
            raise ValueError(f"the student sees {vision_group(student)!r} frames but the env makes none (sensors.{vision_group(student)}=false)")
        self.iteration = 0
        self.action_clip = env.robot_cfg.action_clip
        self.balance = TypeBalance(len(env.type_names), len(env.scan_pattern), cfg.scan_balance_cap)
        check_raised_weight(cfg.scan_raised_weight, cfg.scan_raised_height)
        if student.cfg.scan_raised_class and (student.cfg.scan_weight <= 0 or cfg.raised_class_weight < 0):
            raise ValueError(f"student.scan_raised_class=true learns from the scandots: it needs student.scan_weight > 0 "
                             f"(is {student.cfg.scan_weight}) and distill.raised_class_weight >= 0 (is {cfg.raised_class_weight})")
        if student.cfg.scan_pit_class and cfg.scan_pit_depth <= 0:
            raise ValueError(f"distill.scan_pit_depth={cfg.scan_pit_depth}: choose a depth above 0 m")
        self.raised = {"raised_weight": cfg.scan_raised_weight, "raised_height": cfg.scan_raised_height,
                       "raised_on_estimate": cfg.scan_raised_on_estimate}  # for every scan loss
        if (student.cfg.scan_weight > 0 or cfg.actor_updates > 0) and not latent_holds_scandots(student, env):
            raise ValueError(f"student.latent_dim={student.cfg.latent_dim} but the teacher sees {len(env.scan_pattern)} scandots: "
                             f"scan_weight > 0 or distill.actor_updates > 0 need them equal")
        if cfg.actor_updates > 0 and not (cfg.actor_teacher_inputs or cfg.actor_own_inputs):
            raise ValueError("distill.actor_updates > 0 needs distill.actor_teacher_inputs or distill.actor_own_inputs true: "
                             "the actor's steps fit the labels from one of them")
        if cfg.action_loss not in ACTION_LOSSES:
            raise ValueError(f"distill.action_loss={cfg.action_loss!r}; choose from {ACTION_LOSSES}")
        if cfg.actor_obstacle_weight < 0:
            raise ValueError(f"distill.actor_obstacle_weight={cfg.actor_obstacle_weight}: choose 0 (off) or more")
        n, steps = env.num_envs, cfg.num_steps_per_env
        self.actor_memory = ReplayBuffer(cfg.actor_buffer * steps * n, {
            "obs": ((int(self.obs["policy"].shape[1]),), torch.float32), "own": ((PROPRIO_DIM + student.cfg.latent_dim,), torch.float32),
            "label": ((env.num_actions,), torch.float32), **({"sway": ((), torch.float32)} if cfg.actor_obstacle_weight > 0 else {})},
            self.generator) if cfg.actor_updates > 0 else None
        frames_per_iteration = -(-steps // env.sensors.cfg.camera.period_steps) * n
        self.vision_memory = ReplayBuffer(cfg.vision_buffer * frames_per_iteration, {
            "frame": ((int(self.obs[vision_group(student)].shape[1]) * student.cfg.frame_stack,),
                      BITS if env.sensors.cfg.binary(vision_group(student)) else torch.float16), "proprio": ((PROPRIO_DIM,), torch.float32),
            "heading": ((1,), torch.float32), "h": ((student.cfg.hidden,), torch.float32),
            "scandots": ((len(env.scan_pattern),), torch.float32), "yaw": ((2,), torch.float32), "reset": ((), torch.bool),
            "type": ((), torch.long)},
            self.generator) if cfg.vision_updates > 0 else None
        if cfg.vision_updates > 0 and not 1 <= cfg.vision_sequence <= cfg.vision_batch:
            raise ValueError(f"distill.vision_sequence={cfg.vision_sequence}: choose 1..vision_batch ({cfg.vision_batch}) frames")
        frames_per_robot = cfg.vision_buffer * frames_per_iteration // n
        if cfg.vision_updates > 0 and cfg.vision_sequence > frames_per_robot:
            raise ValueError(f"distill.vision_sequence={cfg.vision_sequence} frames exceeds the {frames_per_robot} "
                             f"frames per robot that distill.vision_buffer={cfg.vision_buffer} iterations hold")
        self.ended_since_frame = torch.zeros(n, dtype=torch.bool)  # robots whose episode ended since the last camera frame
        if cfg.iterations < 1:
            raise ValueError(f"distill.warmup_iterations={cfg.warmup_iterations} + distill.dagger_iterations={cfg.dagger_iterations}: "
                             "choose at least one iteration in all")
        actor_keys = {k: getattr(cfg, f"actor_pretrain_{k}") for k in ("envs", "mixing", "updates", "batch", "buffer")}
        if cfg.actor_pretrain_iterations < 0 or (cfg.actor_pretrain_iterations > 0 and min(actor_keys.values()) < 1):
            raise ValueError(f"distill.actor_pretrain_iterations={cfg.actor_pretrain_iterations}: choose 0 (off), or more with "
                             + ", ".join(f"distill.actor_pretrain_{k}={v}" for k, v in actor_keys.items()) + " each >= 1")
        if cfg.pretrain_frames < 0:
            raise ValueError(f"distill.pretrain_frames={cfg.pretrain_frames}: choose 0 (off) or the fresh frames phase 0 makes")
        if cfg.pretrain_frames > 0:
            self.stream_settings()  # refuses bad pretrain_* keys before any work
        if cfg.pretrain_frames > 0 and cfg.scan_balance_cap > 0:
            raise ValueError("distill.scan_balance_cap > 0 weighs DAgger's scan losses only: the streamed phase 0 does not "
                             "balance types; set distill.pretrain_frames=0 or distill.scan_balance_cap=0")

    def stream_settings(self) -> StreamSettings:
        c = self.cfg
        return StreamSettings(frames=c.pretrain_frames, reuse=c.pretrain_reuse, ring=c.pretrain_ring, batch=c.vision_batch,
                              learning_rate=c.pretrain_learning_rate, firing_rate=c.pretrain_firing_rate,
                              report_every=c.pretrain_report_every, milestones=tuple(c.pretrain_milestones),
                              save_minutes=c.pretrain_save_minutes, cosine=c.pretrain_cosine, raised_weight=c.scan_raised_weight,
                              raised_height=c.scan_raised_height, raised_on_estimate=c.scan_raised_on_estimate)

    def phase_0(self, holdout: dict) -> StreamedPhase0:
        """Phase 0 for this student on this env's teacher-driven frames, its fit held out on ``holdout``
        (``vision_pretraining.collect_frames`` on a terrain of its own); ``run`` it, then DAgger starts from the new
        observations (``after_phase_0``)."""
        in_view = scandots_in_view(self.env)
        mirror = mirror_permutation(self.env.scan_pattern[in_view]) if self.cfg.pretrain_mirror else None
        return StreamedPhase0(self.student, self.teacher, self.env, vision_group(self.student), in_view, self.stream_settings(),
                              holdout, self.generator, self.rng, mirror, self.env.type_names)

    def after_phase_0(self) -> None:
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
            teacher_obs = self.student.privileged_target(obs["policy"])  # what the student learns to see; the teacher acts on the truth
            scandots, types = teacher_obs[:, PROPRIO_DIM:], torch.from_numpy(self.env.track_types())
            self.balance.update(scandots, types)
            with torch.no_grad():
                target = self.teacher(obs).clamp(-self.action_clip, self.action_clip)
            student_action = self.policy(obs)
            if self.policy.state_before_frame is not None:  # a frame seen now, against its own truth
                loss = loss + scan_class_term(self.student, self.policy.state, scandots, self.cfg, self.balance.frame_weights(types))
            if self.actor_memory is not None:
                with torch.no_grad():
                    sway = {"sway": obstacle_sway(self.teacher, obs, target, self.action_clip)} if self.cfg.actor_obstacle_weight > 0 else {}
                self.actor_memory.add(obs=teacher_obs, own=self.policy.actor_input, label=target, **sway)
            if self.vision_memory is not None and self.policy.state_before_frame is not None:
                self.vision_memory.add(frame=self.policy.encoder_input, proprio=teacher_obs[:, :PROPRIO_DIM], heading=obs["heading"],
                                       h=self.policy.state_before_frame, scandots=teacher_obs[:, PROPRIO_DIM:], yaw=teacher_obs[:, YAW_SLICE],
                                       reset=self.ended_since_frame, type=types)
                self.ended_since_frame = torch.zeros(n, dtype=torch.bool)
            state = self.policy.state
            l_act = action_error(student_action, target, self.cfg.action_loss).mean()
            errors = estimate_errors(self.student, state, obs["heading"], teacher_obs[:, YAW_SLICE],
                                     scandots if weights.scan_weight > 0 else None, **self.raised)
            loss = loss + l_act + estimate_loss(self.student, errors, self.balance.frame_weights(types))
            action_loss += l_act.item()
            yaw_loss += errors["yaw_mse"].mean().item()
            scan_loss += errors["scandot_mse"].mean().item() if "scandot_mse" in errors else 0.0
            scan_variance += ((scandots - scandots.mean(0)) ** 2).mean().item()  # the scan loss of the best constant guess
            executed, teacher_acts = mix_actions(self.rng, beta, target, student_action)
            teacher_acted += int(teacher_acts.sum())
            self.last_executed = (executed, target, student_action.detach(), teacher_acts)
            self.obs, rewards, dones, extras = self.env.step(executed)
            self.policy.after_step(executed, rewards, extras)
            self.ended_since_frame |= dones
        self._optimise(loss / self.cfg.num_steps_per_env)
        self.policy.state = Student.detach_state(self.policy.state)
        actor_loss = sum(self._actor_update() for _ in range(self.cfg.actor_updates)) / max(1, self.cfg.actor_updates)
        vision_loss = sum(self._vision_update() for _ in range(self.cfg.vision_updates)) / max(1, self.cfg.vision_updates)
        self.iteration += 1
        steps = self.cfg.num_steps_per_env
        return {"beta": beta, "action_loss": action_loss / steps, "yaw_loss": yaw_loss / steps, "scan_loss": scan_loss / steps,
                "scan_variance": scan_variance / steps, "actor_loss": actor_loss, "vision_loss": vision_loss, "teacher_fraction": teacher_acted / (steps * n)}

    def _optimise(self, loss: torch.Tensor) -> None:
        optimiser_step(self.optimizer, loss, self.student.parameters(), self.cfg.max_grad_norm)

    def _actor_update(self) -> float:
        """One actor-only step on a window-sized batch of buffered teacher observations (teacher yaw and scandots)
        (``actor_teacher_inputs``) and, with ``actor_own_inputs``, the student's own estimates at those steps, against the
        teacher's labels; with ``actor_obstacle_weight``, each step weighed by its obstacle sway."""
        batch = self.actor_memory.sample(self.cfg.num_steps_per_env * self.env.num_envs)
        inputs = [batch["obs"]] * self.cfg.actor_teacher_inputs + [batch["own"]] * self.cfg.actor_own_inputs
        actions = self.student.actor_on(torch.cat(inputs)).reshape(len(inputs), *batch["label"].shape)
        error = action_error(actions, batch["label"], self.cfg.action_loss)  # (inputs, B, actions)
        if "sway" in batch:
            loss = weighted_mean(error.mean((0, 2)), sway_weights(batch["sway"], self.cfg.actor_obstacle_weight))
        else:
            loss = torch.mean(error)
        self._optimise(loss)
        return loss.item()

    def _vision_update(self) -> float:
        """One encoder + GRU step on windows of buffered frames, one robot's consecutive frames each (as many as the
        buffer holds, up to ``vision_sequence``): from the GRU state the first arrived in, unrolled through the rest and
        zeroed where an episode ended, against the scandots and yaw at every frame."""
        memory, n, weights = self.vision_memory, self.env.num_envs, self.student.cfg
        length = min(self.cfg.vision_sequence, len(memory) // n)
        window = memory.sample_windows(self.cfg.vision_batch // self.cfg.vision_sequence, length, n)
        h, loss = window["h"][0][None], torch.zeros(())
        for t in range(length):
            if t:
                h = Student.reset_state({"h": h}, window["reset"][t])["h"]
            seen = self.student.see(window["frame"][t], window["proprio"][t], window["heading"][t], {"h": h})
            errors = estimate_errors(self.student, seen, window["heading"][t], window["yaw"][t],
                                     window["scandots"][t] if weights.scan_weight > 0 else None, **self.raised)
            frame_weights = self.balance.frame_weights(window["type"][t])
            loss = loss + estimate_loss(self.student, errors, frame_weights) + \
                scan_class_term(self.student, seen, window["scandots"][t], self.cfg, frame_weights)
            h = seen["h"]
        self._optimise(loss / length)
        return loss.item() / length
