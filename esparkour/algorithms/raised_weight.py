"""Scandot errors weighted, within each frame, towards raised ground: hurdle bars and the risers of steps up.

Why: on a level-3 hurdle track the bar fills one or two of the 12 scandot rows, and the rest of the frame is flat
ground, so the plain MSE lets the estimate guess the bar away for little loss. The student shipped in sessions 18-20:
its in-view rows correlated 0.20-0.38 with the truth on hurdles (0.51-0.72 on gaps), and it cleared 12.5 % of level-3
hurdles against 96.9 % when handed the true scandots in view (session 18). Weighing whole hurdle frames up
(a type-balanced loss, session 19: docs/findings/loss-weights-and-answer-heads.md) raised hurdles to 21.9 % but
also lifted the flat ground those frames mostly hold, and the gap estimate read pits 0.06-0.09 m too shallow: gaps fell
from 69-72 % to 6-12 %.

Here a scandot whose truth lies ``height`` or more above the nominal ground (reads ``-height`` or less: scandots read
``z_base - offset - h``) weighs ``weight`` against 1 for the rest, and the weights are normalised within each frame.
So a frame's share of the loss does not change, and a gap frame, with nothing raised, counts exactly as before; inside
a hurdle frame the bar takes weight from the flat ground around it. A frame whose whole view reads raised (the
robot crouching) keeps the plain mean.

A student that tells raised ground apart (``student.scan_raised_class``) learns it here too (``scan_class_loss``): per
scandot in view, its "raised or not" answer by cross-entropy, a raised truth weighing ``weight`` as above (a bar missed
fails a jump, one guessed costs a step), and its value under the true answer by squared error.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def raised(truth: torch.Tensor, height: float) -> torch.Tensor:
    """Which scandots of ``truth`` read raised ground: ``height`` or more above the nominal ground."""
    return truth <= -height


def raised_weighted_mse(squared: torch.Tensor, truth: torch.Tensor, weight: float, height: float) -> torch.Tensor:
    """(B,) each frame's mean of ``squared`` (B, K), a scandot whose ``truth`` (B, K) reads ``-height`` or less weighing
    ``weight`` against 1 for the rest, normalised within the frame; the plain mean for ``weight`` 1."""
    if weight == 1.0:
        return squared.mean(1)
    heavy = raised(truth, height)
    weights = 1.0 + (weight - 1.0) * heavy.to(squared.dtype)
    return (squared * weights).sum(1) / weights.sum(1)


def scan_class_loss(
    logits: torch.Tensor, values: torch.Tensor, truth: torch.Tensor, weight: float, height: float, class_weight: float
) -> torch.Tensor:
    """(B,) each frame's mean over its scandots (``truth`` (B, K)) of the squared error of the value under the true
    answer (raised: ``height`` or more above the nominal ground, else ground) plus ``class_weight`` times the answers'
    cross-entropy, a raised truth's weighing ``weight`` against 1. ``logits`` and ``values`` (B, K, 2) are
    ``Student.answers``."""
    classes = raised(truth, height).long()
    value = values.gather(-1, classes.unsqueeze(-1))[..., 0]
    class_weights = torch.tensor([1.0, weight], dtype=logits.dtype)
    entropy = F.cross_entropy(logits.flatten(0, 1), classes.flatten(), weight=class_weights, reduction="none").view_as(
        truth
    )
    return ((value - truth) ** 2 + class_weight * entropy).mean(1)
