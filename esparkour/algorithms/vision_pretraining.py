"""Before distillation, fit the student's encoder to what its camera sees: the in-view scandots (phase 0).

Why: in DAgger the encoder learns only from a sliding window of recent frames, and its estimates stayed weak.
For the student shipped in session 7, driving level-3 gap tracks, the scandots in view correlated 0.3-0.6 with
the truth, with a bias of +0.07 to +0.12 m, and their MSE was 2-4 times a constant guess's
(``python -m esparkour.diagnostics.scan_rows``). Every scandot under the feet comes from those estimates through the
scan memory. So first the teacher drives and ``frames`` camera frames are kept, with the true scandots in view.
Then the encoder, followed by a linear probe from its ``feature_dim`` features to those scandots, is fitted to
them for ``epochs`` passes. The probe is dropped after that, and the GRU and head learn to read the features in
warm-up. The last ``holdout`` share of frames, the latest in time, is held out, and the fit is reported on it
as R^2 = 1 - MSE / variance over all scandots in view: what a single frame tells (``diagnostics.encoder_fit`` compares
encoders on this fit).

Why ``mirror`` (``distill.pretrain_mirror``): the fit is short of data. Over 10 passes of 28800 frames the held-out R^2
stopped at 0.49 while the training error kept falling (0.0146 to 0.0103, held out 0.0204 to 0.0194; session 13). The
camera sits on the trunk's axis and the scandots lie symmetric about it, so a frame flipped left to right is the
view of the mirrored terrain, whose scandots are the same ones swapped across the axis: each batch flips half its
frames and swaps their targets so. On 16000 frames over 6 passes it lowered the held-out MSE from 0.0208 to 0.0201
(R^2 0.419 to 0.437), and over 12 passes from 0.0194 to 0.0190 (R^2 0.457 to 0.468). With it, 64000 frames and robots
that draw a new track at every episode end (the full profile), the training and held-out errors stayed level over 4
passes (0.0183 and 0.0186), and the student cleared 21.9 % of level-3 gaps against 3.1 % without the three (session 14).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from esparkour.algorithms.config import RAISED_HEIGHT, check_raised_weight
from esparkour.algorithms.frame_store import FrameStore
from esparkour.algorithms.raised_weight import raised_weighted_mse
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.encoders import INPUT_SHAPE
from esparkour.policies.motion import MOTION_DIM, mirror_motion, motion_of
from esparkour.policies.student import Student
from esparkour.recording.progress import Progress
from esparkour.snn.calibration import calibrate_firing

PRETRAIN_HOLDOUT = 0.1  # the share of collected frames, the latest, that the fit is reported on


def collect_frames(
    env, teacher: nn.Module, group: str, in_view: np.ndarray, frames: int, log=print
) -> tuple[dict[str, FrameStore | torch.Tensor], int]:
    """Roll the teacher out until ``frames`` camera frames of group ``group`` have arrived (all robots together):
    the encoder's inputs (a ``FrameStore``: bits for time-bin event maps, else float16), the true scandots in view at
    each (float32), its robot's terrain type (``track_types``) and motion (``policies.motion``), in time order; and the
    env steps that took. ``log`` gets a progress line at each tenth of the frames."""
    obs = env.get_observations()
    view = torch.from_numpy(in_view)
    size = obs[group].shape[1]
    data = {
        "frame": FrameStore(frames, size, env.sensors.cfg.binary(group)),  # 64000 time-binned event frames: 323 MB
        "target": torch.empty(frames, int(view.sum())),
        "type": torch.empty(frames, dtype=torch.long),
        "motion": torch.empty(frames, MOTION_DIM),  # what a student with ``encoder_motion`` reads each frame with
    }
    fresh, held, steps = True, 0, 0
    progress = Progress("[distill] pretrain: frames", frames, log)
    clip = env.robot_cfg.action_clip
    with torch.no_grad():
        while True:
            if fresh:
                take = min(env.num_envs, frames - held)
                data["frame"][held : held + take] = obs[group][:take]
                data["target"][held : held + take] = obs["policy"][:take, PROPRIO_DIM:][:, view]
                data["type"][held : held + take] = torch.from_numpy(env.track_types()[:take])
                data["motion"][held : held + take] = motion_of(obs["policy"][:take, :PROPRIO_DIM])
                held += take
                progress.update(held)
                if held >= frames:
                    break
            obs = env.step(teacher(obs).clamp(-clip, clip))[0]
            fresh, steps = env.sensors.new_frame, steps + env.num_envs
    return data, steps


def mirror_permutation(points: np.ndarray) -> torch.Tensor:
    """For scandots at ``points`` (V, 2: x ahead, y left), the index of each one's mirror image across the trunk's axis
    (x, -y): ``target[:, perm]`` are the scandots of the mirrored terrain. Refused where a mirror image is missing."""
    flipped = points * np.array([1.0, -1.0])
    distance = np.linalg.norm(flipped[:, None, :] - points[None, :, :], axis=2)
    perm = distance.argmin(1)
    if not np.all(distance[np.arange(len(points)), perm] < 1e-6):
        raise ValueError("distill.pretrain_mirror=true needs the scandots in view symmetric about the trunk's axis")
    return torch.from_numpy(perm)


def mirror_frames(frames: torch.Tensor) -> torch.Tensor:
    """Flat frames (B, ... x 58 x 87, any channels and time bins) flipped left to right."""
    return frames.reshape(len(frames), -1, INPUT_SHAPE[2]).flip(-1).reshape(frames.shape)


def held_out_frames(frames: int, holdout: float) -> int:
    return max(1, int(round(holdout * frames)))


def pretrain_encoder(
    student: Student,
    data: dict[str, FrameStore | torch.Tensor],
    epochs: int,
    batch: int,
    learning_rate: float,
    holdout: float,
    firing_rate: float,
    generator: torch.Generator,
    log=print,
    mirror: torch.Tensor | None = None,
    type_names: Sequence[str] = (),
    raised_weight: float = 1.0,
    raised_height: float = RAISED_HEIGHT,
) -> dict[str, float]:
    """Fit ``student.encoder`` and a linear probe to ``data`` (``collect_frames``); returns the held-out fit. A spiking
    encoder is first scaled to fire at ``firing_rate`` on the first ``batch`` frames (``snn.calibration``; 0: not).
    With ``mirror`` (``mirror_permutation`` of the targets' scandots) half of each batch is flipped left to right.
    Where ``data`` holds each frame's terrain type, of ``type_names``, the held-out fit is also reported per type. A
    ``raised_weight`` other than 1 weighs, within each frame, its scandots of raised ground so (``raised_weight``)."""
    check_raised_weight(raised_weight, raised_height)
    n = len(data["frame"])
    n_test = held_out_frames(n, holdout)
    train, test = slice(0, n - n_test), slice(n - n_test, n)
    if type_names and "type" not in data:
        raise ValueError("a per-type fit needs each frame's terrain type (collect_frames' 'type')")
    rates: list[float] = []
    if student.cfg.spiking and firing_rate > 0:
        rates = calibrate_firing(student.encoder.net, student.code_frames(data["frame"][:batch]), firing_rate)
        log(
            f"[distill] pretrain: encoder scaled to fire at {firing_rate:g}: rates "
            + " ".join(f"{r:.3f}" for r in rates)
        )
    target_mean = data["target"][train].mean(0)
    probe = nn.Linear(student.cfg.feature_dim, data["target"].shape[1])
    nn.init.zeros_(probe.weight)
    with torch.no_grad():
        probe.bias.copy_(target_mean)  # start from the constant guess
    params = list(student.encoder.parameters()) + list(probe.parameters()) + student.motion_parameters()
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    steps = (n - n_test) // batch
    started = time.perf_counter()
    result: dict[str, float] = {}
    for epoch in range(epochs):
        student.encoder.train()
        order = torch.randperm(n - n_test, generator=generator)
        train_loss = 0.0
        progress = Progress(f"[distill] pretrain epoch {epoch + 1}/{epochs}: step", steps, log)
        for s in range(steps):
            index = order[s * batch : (s + 1) * batch]
            frames, target, motion = data["frame"][index], data["target"][index], _motion(data, index)
            if mirror is not None:
                flip = torch.rand(len(index), generator=generator) < 0.5
                frames = torch.where(flip[:, None], mirror_frames(frames), frames)
                target = torch.where(flip[:, None], target[:, mirror], target)
                motion = None if motion is None else torch.where(flip[:, None], mirror_motion(motion), motion)
            estimate = probe(student.encode(frames, motion))
            loss = raised_weighted_mse((estimate - target) ** 2, target, raised_weight, raised_height).mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(params, 1.0)
            optimizer.step()
            train_loss += loss.item() / steps
            progress.update(s + 1, f"train mse so far {train_loss * steps / (s + 1):.4f}")
        result = {
            "epoch": epoch,
            "train_mse": train_loss,
            **held_out_fit(student, probe, data, test, batch, type_names),
        }
        log(
            f"[distill] pretrain epoch {epoch + 1}/{epochs}  train mse {train_loss:.4f}  held-out mse "
            f"{result['held_out_mse']:.4f}"
            f" (variance {result['held_out_variance']:.4f}, R^2 {result['held_out_r2']:.3f}"
            + "".join(f", {k} {result[f'held_out_{k}_r2']:.3f}" for k in type_names if f"held_out_{k}_r2" in result)
            + f")  {time.perf_counter() - started:.0f} s"
        )
    return {
        **result,
        "calibrated_rates": rates,
        "frames": n,
        "held_out_frames": n_test,
        "seconds": round(time.perf_counter() - started, 1),
    }


def held_out_fit(
    student: Student,
    probe: nn.Linear,
    data: dict[str, FrameStore | torch.Tensor],
    test: slice,
    batch: int,
    type_names: Sequence[str] = (),
) -> dict[str, float]:
    """MSE, variance and R^2 over the held-out frames, and per terrain type (``held_out_<type>_r2``...) where named."""
    student.encoder.eval()
    target = data["target"][test]
    with torch.no_grad():
        estimate = torch.cat(
            [
                probe(student.encode(data["frame"][part], _motion(data, part)))
                for part in (slice(i, min(i + batch, test.stop)) for i in range(test.start, test.stop, batch))
            ]
        )
    fit = _fit(estimate, target, "held_out")
    types = data["type"][test] if type_names else None
    for t, name in enumerate(type_names):
        of_type = types == t
        if of_type.any():
            fit.update(_fit(estimate[of_type], target[of_type], f"held_out_{name}"))
    return fit


def _motion(data: dict, index) -> torch.Tensor | None:
    """The motion of frames ``index`` of ``data``, where it holds them (``collect_frames`` does)."""
    return data["motion"][index] if "motion" in data else None


def _fit(estimate: torch.Tensor, target: torch.Tensor, prefix: str) -> dict[str, float]:
    mse = float(torch.mean((estimate - target) ** 2))
    variance = float(target.var(0, unbiased=False).mean())
    return {
        f"{prefix}_mse": mse,
        f"{prefix}_variance": variance,
        f"{prefix}_r2": 1.0 - mse / variance if variance > 0 else math.nan,
    }
