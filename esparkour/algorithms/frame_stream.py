"""Phase 0 streamed: the teacher drives, its frames flow through a bounded ring, and the encoder trains as they come.

Why: the fit of the in-view scandots grew with every rise in phase-0 frames (64000 -> 192000 -> 400000 frames: held-out
R^2 0.288 -> 0.370 -> 0.410), but a store filled before the fit held 2.0 GB at 400000 frames, so memory, not time,
set the number of frames. Here each fresh frame is drawn ``reuse`` times on average while it sits in a ring of the
last ``ring`` frames (uniform draws: consecutive frames of one robot are alike, so a batch must mix many moments), and
the run is as long as its time allows.

The held-out fit is measured on frames of a terrain no training frame comes from (``holdout_seed``), the same frames at
every report, so a run's rows of R^2 against frames form one curve. The state (encoder, probe, optimiser, counters, the
curve, RNG states) is saved every ``save_minutes`` and a run continues from it after a kill, losing at most that
interval of updates; the ring itself is not saved (661 MB at 131072 frames) but filled anew, so the frames that waited
in it at the kill (``window``, about a quarter of the ring) go untrained and are made again in about a minute.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field, fields
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from esparkour.algorithms.depth_target import DepthTarget, spatial_map
from esparkour.algorithms.frame_store import FrameStore
from esparkour.algorithms.raised_weight import raised_weighted_mse
from esparkour.algorithms.vision_pretraining import held_out_fit, mirror_frames
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.checkpoint import grow_param_group
from esparkour.policies.motion import MOTION_DIM, mirror_motion, motion_of
from esparkour.policies.student import Student
from esparkour.snn.calibration import calibrate_firing


class RingBatch(NamedTuple):
    """Frames drawn from a ``FrameRing`` (float32), with their targets, types, and depth targets and motion where the
    ring holds them (else None)."""

    frames: torch.Tensor
    target: torch.Tensor
    type: torch.Tensor
    depth: torch.Tensor | None
    motion: torch.Tensor | None


class FrameRing:
    """The last ``capacity`` flat frames with their targets, terrain types, (with a ``depth_grid``) depth targets and
    (with ``motion``) the motion each was seen with, and the draws still owed to them.

    Each frame added is owed ``draws`` draws (a fraction as a chance of one more), held as tickets; ``take`` draws a
    batch of tickets uniformly without replacement, so every frame is trained on as often as it is owed, at a random
    moment while it waits: a shuffle buffer. Tickets of a frame that is overwritten before they are drawn are dropped.
    """

    def __init__(
        self,
        capacity: int,
        frame_size: int,
        binary: bool,
        target_dim: int,
        depth_grid: tuple[int, int] | None = None,
        motion: bool = False,
    ):
        if capacity < 1:
            raise ValueError(f"a frame ring needs a capacity of at least 1 frame, got {capacity}")
        self.capacity = capacity
        self.frames = FrameStore(capacity, frame_size, binary)
        self.target = torch.zeros(capacity, target_dim)
        self.type = torch.zeros(capacity, dtype=torch.long)
        self.depth = None if depth_grid is None else torch.zeros(capacity, *depth_grid, dtype=torch.float16)
        self.motion = torch.zeros(capacity, MOTION_DIM) if motion else None
        self.tickets = torch.zeros(0, dtype=torch.long)  # ring slots owed a draw, one entry per draw
        self.next = 0  # where the next frame goes
        self.count = 0  # frames held

    def __len__(self) -> int:
        return self.count

    @property
    def pending(self) -> int:
        """Draws owed to the frames held."""
        return len(self.tickets)

    @property
    def nbytes(self) -> int:
        depth = 0 if self.depth is None else self.depth.numel() * 2
        motion = 0 if self.motion is None else self.motion.numel() * 4
        return self.frames.nbytes + self.target.numel() * 4 + self.type.numel() * 8 + depth + motion

    def add(
        self,
        frames: torch.Tensor,
        target: torch.Tensor,
        types: torch.Tensor,
        draws: float,
        generator: torch.Generator,
        depth: torch.Tensor | None = None,
        motion: torch.Tensor | None = None,
    ) -> None:
        """Write frames (B, size), targets (B, K), types (B,) and, in a ring with a depth grid, depth targets (B, *grid)
        and, in one with motion, the motion (B, MOTION_DIM), over the oldest held, each owed ``draws`` draws."""
        if (depth is None) != (self.depth is None):
            raise ValueError("a ring with a depth grid takes depth targets with every frame, and one without none")
        if (motion is None) != (self.motion is None):
            raise ValueError("a ring with motion takes the motion of every frame, and one without none")
        frames, target, types = frames[-self.capacity :], target[-self.capacity :], types[-self.capacity :]
        slots = (self.next + torch.arange(len(frames))) % self.capacity
        if self.count == self.capacity:
            self.tickets = self.tickets[~torch.isin(self.tickets, slots)]
        self.frames[slots] = frames
        self.target[slots] = target
        self.type[slots] = types
        if depth is not None:
            self.depth[slots] = depth[-self.capacity :].to(torch.float16)
        if motion is not None:
            self.motion[slots] = motion[-self.capacity :]
        whole = int(draws)
        extra = (torch.rand(len(slots), generator=generator) < draws - whole).long()
        self.tickets = torch.cat([self.tickets, slots.repeat_interleave(whole + extra)])
        self.next = (self.next + len(frames)) % self.capacity
        self.count = min(self.capacity, self.count + len(frames))

    def take(self, batch: int, generator: torch.Generator) -> RingBatch:
        """Up to ``batch`` frames, their tickets drawn uniformly and spent."""
        if not self.pending:
            raise ValueError("no draws are owed to the frames in this ring")
        order = torch.randperm(self.pending, generator=generator)
        slots, self.tickets = self.tickets[order[:batch]], self.tickets[order[batch:]]
        depth = None if self.depth is None else self.depth[slots].float()
        motion = None if self.motion is None else self.motion[slots]
        return RingBatch(self.frames[slots], self.target[slots], self.type[slots], depth, motion)


@dataclass
class StreamSettings:
    """How phase 0 streams (``DistillConfig``'s ``pretrain_*`` keys, which it checks)."""

    frames: int  # fresh frames to make in all
    reuse: float  # draws per fresh frame, on average
    ring: int  # frames the ring holds
    batch: int
    learning_rate: float
    firing_rate: float  # a spiking encoder is scaled to fire at this rate before the first update (0: not)
    report_every: int  # frames between held-out fits (each row of the curve)
    milestones: Sequence[int] = ()  # frame counts at which a checkpoint is kept
    save_minutes: float = 5.0
    raised_weight: float = 1.0
    raised_height: float = 0.1
    depth_weight: float = 0.0  # weight of the dense depth target against the scandots' (0: off; ``depth_target``)

    @property
    def window(self) -> int:
        """Draws kept owed before a batch is taken: a quarter of the ring's frames' worth, so that a batch mixes frames
        of many moments (the shuffle buffer's size) and a frame is drawn before it is overwritten."""
        return max(self.batch, round(min(self.ring, self.frames) // 4 * self.reuse))

    @property
    def total_updates(self) -> int:
        """About the updates a run makes: every draw owed, in batches (the last may be short)."""
        return max(1, math.ceil(self.frames * self.reuse / self.batch))


@dataclass
class StreamCounters:
    frames: int = 0  # fresh frames made (held-out frames not counted)
    updates: int = 0
    env_steps: int = 0
    seconds: float = 0.0  # wall time over every run of this phase 0
    unstable_resets: int = 0  # robots reset after a physics blow-up while the teacher drove (each counts as a fall)
    calibrated: bool = False  # a spiking encoder was scaled to its firing rate (once, on the first frames)
    rows: list[dict] = field(default_factory=list)  # the curve: one held-out fit per ``report_every`` frames
    depth_updates: int = 0  # updates that also fitted the depth target (a run may add it to a phase 0 without it)


class StreamedPhase0:
    """Phase 0 on a stream of teacher-driven frames; ``run`` drives and fits until ``settings.frames`` frames are made.

    ``env`` must have the student's camera on; ``in_view`` marks the scandots the camera sees (the targets);
    ``holdout`` holds frames, their true scandots in view and their types (``vision_pretraining.collect_frames``) from a
    terrain the training frames never come from.
    """

    def __init__(
        self,
        student: Student,
        teacher: nn.Module,
        env,
        group: str,
        in_view: np.ndarray,
        settings: StreamSettings,
        holdout: dict,
        generator: torch.Generator,
        rng: np.random.Generator,
        mirror: torch.Tensor | None = None,
        type_names: Sequence[str] = (),
    ):
        self.student, self.teacher, self.env, self.group, self.s = student, teacher, env, group, settings
        self.view = torch.from_numpy(in_view)
        self.holdout = holdout
        self.generator, self.rng, self.mirror, self.type_names = generator, rng, mirror, tuple(type_names)
        self.probe = nn.Linear(student.cfg.feature_dim, int(self.view.sum()))
        nn.init.zeros_(
            self.probe.weight
        )  # its bias is set to the first frames' mean as updates start: a constant guess
        self.params = (
            list(student.encoder.parameters()) + list(self.probe.parameters()) + student.motion_parameters()
        )  # the motion's last: a phase 0 saved without them goes on with them (``load_state_dict``)
        self.optimizer = torch.optim.Adam(self.params, lr=settings.learning_rate)
        self.depth = None
        if settings.depth_weight > 0:
            self.depth = DepthTarget(
                student.encoder,
                student.in_channels,
                student.timesteps,
                settings.depth_weight,
                settings.learning_rate,
                env.sensors.cfg.camera.max_depth,
            )
        frame_size = int(env.get_observations()[group].shape[1])
        self.ring = FrameRing(
            settings.ring,
            frame_size,
            env.sensors.cfg.binary(group),
            int(self.view.sum()),
            None if self.depth is None else self.depth.grid,
            motion=student.cfg.encoder_motion,
        )
        self.counters = StreamCounters()
        self.calibrated_rates: list[float] = []
        self._train_loss, self._train_steps = 0.0, 0

    # ---- the run -------------------------------------------------------------------------------------------------
    def run(
        self, save: Callable[[], None], milestone: Callable[[int], None], log: Callable[[str], None] = print
    ) -> dict:
        """Drive and fit to ``settings.frames`` frames; ``save`` is called every ``save_minutes`` and at the end,
        ``milestone(frames)`` as each of ``settings.milestones`` is passed. Returns the last held-out fit and the
        totals."""
        s, c, n = self.s, self.counters, self.env.num_envs
        log(
            f"[distill] phase 0 streamed: {c.frames}/{s.frames} frames made, {c.updates}/{s.total_updates} updates of "
            f"{s.batch}; ring of {s.ring} frames ({self.ring.nbytes / 2**20:.0f} MB), {s.reuse:g} draws a frame, a "
            "batch "
            f"taken once {s.window} draws wait; held-out fit on {len(self.holdout['target'])} frames every "
            f"{s.report_every}" + ("" if self.depth is None else f"; {self.depth}")
        )
        obs = self.env.get_observations()
        clip = self.env.robot_cfg.action_clip
        started = last_save = time.perf_counter()
        seconds_before, frames_before = c.seconds, c.frames
        fresh = self.depth is None or self.env.sensors.last_render is not None  # depth comes with a render
        while c.frames < s.frames:
            if fresh:
                take = min(n, s.frames - c.frames)
                target = obs["policy"][:take, PROPRIO_DIM:][:, self.view]
                self.ring.add(
                    obs[self.group][:take],
                    target,
                    torch.from_numpy(self.env.track_types()[:take]),
                    s.reuse,
                    self.generator,
                    None if self.depth is None else self.depth.targets(self.env.sensors.last_render.depth[:take]),
                    motion_of(obs["policy"][:take, :PROPRIO_DIM]) if self.ring.motion is not None else None,
                )
                passed = [m for m in s.milestones if c.frames < m <= c.frames + take]
                reports = (c.frames + take) // s.report_every - c.frames // s.report_every
                c.frames += take
                self._train(c.frames >= s.frames, log)
                c.seconds = seconds_before + time.perf_counter() - started
                if reports or c.frames >= s.frames:
                    self._report(log, (c.frames - frames_before) / max(1e-9, c.seconds - seconds_before))
                for m in passed:
                    milestone(m)
                if c.frames >= s.frames:
                    break
            if time.perf_counter() - last_save >= 60 * s.save_minutes:  # checked every step, not only at frames
                last_save = time.perf_counter()  # saves start every save_minutes: the write is inside the interval
                save()
            with torch.no_grad():
                obs, _, _, extras = self.env.step(self.teacher(obs).clamp(-clip, clip))
            c.unstable_resets += int(extras["log"]["Episode/unstable_resets"])
            fresh = self.env.sensors.new_frame
            c.env_steps += n
        save()
        return {
            **(c.rows[-1] if c.rows else {}),
            "frames": c.frames,
            "updates": c.updates,
            "env_steps": c.env_steps,
            "seconds": round(c.seconds, 1),
            "calibrated_rates": self.calibrated_rates,
        }

    def _train(self, last: bool, log: Callable[[str], None]) -> None:
        """Take batches while more draws are owed than the window keeps (all of them after the ``last`` frames)."""
        s, c = self.s, self.counters
        keep = 0 if last else s.window
        if self.ring.pending < keep + s.batch and not (last and self.ring.pending):
            return
        if not c.calibrated:
            c.calibrated = True
            with torch.no_grad():
                self.probe.bias.copy_(self.ring.target[: len(self.ring)].mean(0))  # a constant guess to start from
            if self.student.cfg.spiking and s.firing_rate > 0:
                frames = self.ring.frames[: min(s.batch, len(self.ring))]
                self.calibrated_rates = calibrate_firing(
                    self.student.encoder.net, self.student.code_frames(frames), s.firing_rate
                )
                log(
                    f"[distill] phase 0: encoder scaled to fire at {s.firing_rate:g}: rates "
                    + " ".join(f"{r:.3f}" for r in self.calibrated_rates)
                )
        while self.ring.pending >= keep + s.batch or (last and self.ring.pending):
            self._train_loss += self.update()
            self._train_steps += 1

    def update(self) -> float:
        """One step of the encoder and probe (and the depth head) on a batch drawn from the ring (half of it mirrored
        where ``mirror``); returns the scandots' loss."""
        self.student.encoder.train()
        frames, target, _, depth, motion = self.ring.take(self.s.batch, self.generator)
        if self.mirror is not None:
            flip = torch.rand(len(frames), generator=self.generator) < 0.5
            frames = torch.where(flip[:, None], mirror_frames(frames), frames)
            target = torch.where(flip[:, None], target[:, self.mirror], target)
            if depth is not None:
                depth = torch.where(flip[:, None, None], depth.flip(-1), depth)
            if motion is not None:
                motion = torch.where(flip[:, None], mirror_motion(motion), motion)
        with nullcontext({}) if self.depth is None else spatial_map(self.student.encoder) as seen:
            estimate = self.probe(self.student.encode(frames, motion))
        loss = raised_weighted_mse((estimate - target) ** 2, target, self.s.raised_weight, self.s.raised_height).mean()
        total = loss if self.depth is None else loss + self.depth.loss(seen["map"], depth)
        self.optimizer.zero_grad(set_to_none=True)
        if self.depth is not None:
            self.depth.zero_grad()
        total.backward()
        nn.utils.clip_grad_norm_(self.params, 1.0)
        self.optimizer.step()
        if self.depth is not None:
            self.depth.step()
            self.counters.depth_updates += 1
        self.counters.updates += 1
        return loss.item()

    def _report(self, log: Callable[[str], None], frames_per_s: float) -> None:
        c = self.counters
        n = len(self.holdout["target"])
        fit = held_out_fit(self.student, self.probe, self.holdout, slice(0, n), self.s.batch, self.type_names)
        row = {
            "frames": c.frames,
            "updates": c.updates,
            "env_steps": c.env_steps,
            "wall_s": round(c.seconds, 1),
            "unstable_resets": c.unstable_resets,
            "train_mse": self._train_loss / self._train_steps if self._train_steps else math.nan,
            **({} if self.depth is None else {"train_depth_mse": self.depth.mean_loss()}),
            **fit,
        }
        self._train_loss, self._train_steps = 0.0, 0
        c.rows.append(row)
        log(
            f"[distill] phase 0 frames {c.frames}/{self.s.frames}  updates {c.updates}  train mse "
            f"{row['train_mse']:.4f}  "
            f"held-out mse {fit['held_out_mse']:.4f} (R^2 {fit['held_out_r2']:.3f}"
            + "".join(f", {k} {fit[f'held_out_{k}_r2']:.3f}" for k in self.type_names if f"held_out_{k}_r2" in fit)
            + f")  {frames_per_s:.0f} frames/s  {c.seconds:.0f} s, about "
            f"{(self.s.frames - c.frames) / max(frames_per_s, 1e-9):.0f} s left"
            + (f"  {c.unstable_resets} robots reset after a physics blow-up" if c.unstable_resets else "")
        )

    # ---- checkpoints ---------------------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The probe, optimiser, counters and curve; the RNGs it draws from are its caller's to save
        (``rng_states``)."""
        return {
            "probe": self.probe.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "counters": asdict(self.counters),
            "calibrated_rates": self.calibrated_rates,
            **({} if self.depth is None else self.depth.state_dict()),
        }

    def load_state_dict(self, state: dict) -> None:
        """Go on from a saved ``state_dict``; one that does not fit this student and camera is refused
        (``check_state``)."""
        check_state(state, self.probe.in_features, self.probe.out_features)
        self.probe.load_state_dict(state["probe"])
        self.optimizer.load_state_dict(grow_param_group(state["optimizer"], len(self.params)))
        self.counters = StreamCounters(**state["counters"])
        self.calibrated_rates = list(state["calibrated_rates"])
        if self.depth is not None:  # a saved head is ignored with the target off
            self.depth.load_state_dict(state)


STATE_KEYS = ("probe", "optimizer", "counters", "calibrated_rates")


def check_state(state: dict, features: int, in_view: int) -> None:
    """Refuse (``ValueError``) a saved phase-0 state that cannot go on with a student of ``features`` encoder features
    and a camera that sees ``in_view`` scandots: parts missing, a probe of other sizes (the camera moved: another
    ``sensors.camera`` sees other scandots), or counters this version does not know. Why here and not by torch: its
    errors name neither the file's part nor the key to set."""
    missing = [k for k in STATE_KEYS if k not in state]
    if missing:
        raise ValueError(f"its phase-0 state lacks {', '.join(missing)}")
    weight = state["probe"].get("weight") if isinstance(state["probe"], dict) else None
    shape = tuple(weight.shape) if isinstance(weight, torch.Tensor) else None
    if shape != (in_view, features):
        saved = f"{shape[1]} encoder features to {shape[0]}" if shape is not None and len(shape) == 2 else "nothing to"
        raise ValueError(
            f"its phase-0 probe maps {saved} scandots in view, this student and camera {features} to {in_view}: "
            "resume with the sensors.camera and student.feature_dim it was saved with"
        )
    unknown = sorted(set(state["counters"]) - {f.name for f in fields(StreamCounters)})
    if unknown:
        raise ValueError(f"its phase-0 counters hold {', '.join(unknown)}, which this esparkour does not know")
