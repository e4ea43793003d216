"""Scandot errors weighted, within each frame, towards raised ground: hurdle bars and the risers of steps up.

Why: on a level-3 hurdle track the bar fills one or two of the 12 scandot rows, and the rest of the frame is flat
ground, so the plain MSE lets the estimate guess the bar away for little loss. The student shipped in sessions 18-20: its in-view rows
correlated 0.20-0.38 with the truth on hurdles (0.51-0.72 on gaps), and it cleared 12.5 % of level-3 hurdles
against 96.9 % when handed the true scandots in view (session 18). Weighing whole hurdle frames up
(``algorithms.type_balance``, session 19) raised hurdles to 21.9 % but also lifted the flat ground those frames mostly
hold, and the gap estimate read pits 0.06-0.09 m too shallow: gaps fell from 69-72 % to 6-12 %.

Here a scandot whose truth lies ``height`` or more above the nominal ground (reads ``-height`` or less: scandots read
``z_base - offset - h``) weighs ``weight`` against 1 for the rest, and the weights are normalised within each frame.
So a frame's share of the loss does not change, and a gap frame, with nothing raised, counts exactly as before; inside
a hurdle frame the bar takes weight from the flat ground around it. A frame whose whole view reads raised (the
robot crouching) keeps the plain mean.

With ``estimate`` given (``distill.scan_raised_on_estimate``), a scandot the estimate reads raised weighs ``weight``
too, though its truth is flat: a bar guessed where there is none then costs as much as a bar missed. Why: weighing the
truth's bars alone makes guessing one cheap, and the session-20 student's estimate read hurdle tracks 0.016-0.037 m
too high on every row (the unweighted student's 0.004-0.014 m; ``reports.scan_rows``, session 22).

A student that tells raised ground apart (``student.scan_raised_class``) learns it here too (``raised_class_loss``): per
scandot in view, its "raised or not" answer by cross-entropy, a raised truth weighing ``weight`` as above (a bar missed
fails a jump, one guessed costs a step), and its value under the true answer by squared error.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

RAISED_HEIGHT = 0.08  # m: above level-3 roughness (at most 0.035 m) and the base's bob, below the lowest hurdle and step (0.1 m)


def check_raised_weight(weight: float, height: float) -> None:
    """Refuse a weight or height that would make the loss meaningless (``ValueError`` naming the keys)."""
    if weight <= 0 or height <= 0:
        raise ValueError(f"distill.scan_raised_weight={weight}, scan_raised_height={height}: choose a weight above 0 "
                         "(1: every scandot alike) and a height above 0 m")


def raised(truth: torch.Tensor, height: float) -> torch.Tensor:
    """Which scandots of ``truth`` read raised ground: ``height`` or more above the nominal ground."""
    return truth <= -height


def raised_weighted_mse(squared: torch.Tensor, truth: torch.Tensor, weight: float, height: float,
                        estimate: torch.Tensor | None = None) -> torch.Tensor:
    """(B,) each frame's mean of ``squared`` (B, K), a scandot whose ``truth`` (B, K), or ``estimate`` where given,
    reads ``-height`` or less weighing ``weight`` against 1 for the rest, normalised within the frame; the plain mean
    for ``weight`` 1."""
    if weight == 1.0:
        return squared.mean(1)
    heavy = raised(truth, height)
    if estimate is not None:
        heavy = heavy | raised(estimate.detach(), height)
    weights = 1.0 + (weight - 1.0) * heavy.to(squared.dtype)
    return (squared * weights).sum(1) / weights.sum(1)


def raised_class_loss(logit: torch.Tensor, raised_value: torch.Tensor, ground_value: torch.Tensor, truth: torch.Tensor,
                      weight: float, height: float, class_weight: float) -> torch.Tensor:
    """(B,) each frame's mean over its scandots (B, K each) of the squared error of the value under the true answer
    (``raised_value`` where ``truth`` reads raised, else ``ground_value``) plus ``class_weight`` times the cross-entropy
    of ``logit`` (raised or not), a raised truth's weighing ``weight`` against 1."""
    heavy = raised(truth, height)
    value = torch.where(heavy, raised_value, ground_value)
    entropy = F.binary_cross_entropy_with_logits(logit, heavy.to(logit.dtype), reduction="none",
                                                 pos_weight=torch.tensor(weight, dtype=logit.dtype))
    return ((value - truth) ** 2 + class_weight * entropy).mean(1)
