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

A student that tells raised ground apart (``student.scan_raised_class``) learns it here too (``scan_class_loss``): per
scandot in view, its "raised or not" answer by cross-entropy, a raised truth weighing ``weight`` as above (a bar missed
fails a jump, one guessed costs a step), and its value under the true answer by squared error. With
``student.scan_pit_class`` the answer is one of three, the third a pit (a gap's floor), whose truths weigh ``weight``
too: a pit missed fails a gap as a bar missed fails a jump.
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


def answer_classes(truth: torch.Tensor, height: float, pit_depth: float | None = None) -> torch.Tensor:
    """(B, K) each scandot's true answer, as its index in ``policies.student.ANSWERS``: 1 raised (``height`` or more above
    the nominal ground), 2 a pit (``pit_depth`` or more below it, where given), else 0, the ground."""
    classes = raised(truth, height).long()
    if pit_depth is not None:
        classes = torch.where(truth >= pit_depth, torch.full_like(classes, 2), classes)
    return classes


def scan_class_loss(logits: torch.Tensor, values: torch.Tensor, truth: torch.Tensor, weight: float, height: float,
                    class_weight: float, pit_depth: float | None = None) -> torch.Tensor:
    """(B,) each frame's mean over its scandots (``truth`` (B, K)) of the squared error of the value under the true
    answer plus ``class_weight`` times the answers' cross-entropy, a raised or pit truth's weighing ``weight`` against 1.
    ``logits`` and ``values`` (B, K, A) are ``Student.answers``: A = 2 (ground, raised), or 3 with a pit at
    ``pit_depth``. With two answers the cross-entropy is the binary one of the raised logit."""
    if logits.shape[-1] != 2 + (pit_depth is not None):
        raise ValueError(f"{logits.shape[-1]} answers need a pit depth exactly when there are 3 (pit_depth={pit_depth})")
    classes = answer_classes(truth, height, pit_depth)
    value = values.gather(-1, classes.unsqueeze(-1))[..., 0]
    class_weights = torch.tensor([1.0] + [weight] * (logits.shape[-1] - 1), dtype=logits.dtype)
    entropy = F.cross_entropy(logits.flatten(0, 1), classes.flatten(), weight=class_weights, reduction="none").view_as(truth)
    return ((value - truth) ** 2 + class_weight * entropy).mean(1)
