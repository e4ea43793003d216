"""Scan losses balanced across terrain types: each frame's scandot error weighs by how little its type's terrain varies.

Why: the plain scandot MSE is mostly the pits'. Over the teacher driving distill's world (levels 0-6), the scandots in
view vary 0.064 on gap tracks, 0.081 on parkour and 0.030 on steps, but 0.0058 on hurdles (flat: 0.00015; all types
0.043; ``python -m esparkour.reports.type_variance``). A hurdle is one raised bar, and guessing it away costs the MSE little, so the encoder learned pits and barely
hurdles: on level-3 hurdle tracks its in-view rows correlated 0.20-0.38 with the truth against 0.51-0.72 on gaps, and
the student cleared 12.5 % of hurdles against 96.9 % when handed the true in-view scandots (session 18).

With a ``cap`` > 0, a frame of type t weighs V / max(V_t, V / cap), V_t being the mean variance of the scandots over
the frames of that type seen so far and V that over all of them: every type's error then counts as its share of what a
constant guess would err there (1 - R^2), and a type that barely varies (flat) weighs at most ``cap``. The loss is the
weighted mean over the batch, so with all weights equal it is the plain MSE.

Measured (session 19; DAgger alone from the same phase-0 encoder, seeds 1 and 2, level 3): the balance trades pits
for hurdles. At cap 10 hurdles rose from 12.5 and 0 % to 21.9 % and gaps fell from 69-72 % to 6-12 %; at cap 2,
hurdles 9-16 % and gaps 41-56 %. Neither beat the plain loss over the five types, so ``distill.scan_balance_cap``
is 0 (off) by default. Hurdle frames are mostly flat ground too, so weighing whole frames also lifts the flat prior:
the gap estimate read 0.06-0.09 m too shallow at cap 10.
"""

from __future__ import annotations

import torch


class TypeBalance:
    """Running per-type scandot statistics (counts, sums, sums of squares per scandot) and the weights they give."""

    def __init__(self, num_types: int, num_scandots: int, cap: float):
        if cap < 0:
            raise ValueError(f"a type-balanced scan loss needs a weight cap >= 0 (0: off), got {cap}")
        self.cap = cap
        self.count = torch.zeros(num_types, dtype=torch.float64)
        self.sum = torch.zeros(num_types, num_scandots, dtype=torch.float64)
        self.sum_squares = torch.zeros(num_types, num_scandots, dtype=torch.float64)

    @property
    def enabled(self) -> bool:
        return self.cap > 0

    def update(self, scandots: torch.Tensor, types: torch.Tensor) -> None:
        """Add frames ``scandots`` (B, K) of terrain types ``types`` (B,) to the statistics."""
        if not self.enabled:
            return
        x = scandots.detach().to(torch.float64)
        self.count.index_add_(0, types, torch.ones(len(types), dtype=torch.float64))
        self.sum.index_add_(0, types, x)
        self.sum_squares.index_add_(0, types, x ** 2)

    def type_variances(self) -> torch.Tensor:
        """(types,) the mean over scandots of each type's variance so far (0 where a type has under two frames)."""
        variance = _mean_variance(self.count, self.sum, self.sum_squares)
        return torch.where(self.count >= 2, variance, torch.zeros_like(variance))

    def type_weights(self) -> torch.Tensor:
        """(types,) V / max(V_t, V / cap); 1 for every type before two frames of one have been seen, or when off."""
        if not self.enabled or self.count.sum() < 2:
            return torch.ones(len(self.count))
        overall = _mean_variance(self.count.sum(), self.sum.sum(0), self.sum_squares.sum(0))
        if overall <= 0:
            return torch.ones(len(self.count))
        weights = overall / torch.maximum(self.type_variances(), overall / self.cap)
        return torch.where(self.count >= 2, weights, torch.ones_like(weights)).float()

    def frame_weights(self, types: torch.Tensor) -> torch.Tensor | None:
        """(B,) the weight of each frame of ``types``; None when off (every frame weighs alike)."""
        return self.type_weights()[types] if self.enabled else None


def _mean_variance(count: torch.Tensor, total: torch.Tensor, total_squares: torch.Tensor) -> torch.Tensor:
    """The mean over scandots (the last axis) of the variance that ``count`` frames with these sums and sums of squares
    hold: per type for (types,) counts, overall for a scalar one."""
    n = count.clamp(min=1)[..., None]
    return (total_squares / n - (total / n) ** 2).clamp(min=0).mean(-1)


def weighted_mean(errors: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    """The mean of per-frame ``errors`` (B,) weighted by ``weights`` (B,), or the plain mean without them."""
    if weights is None:
        return errors.mean()
    return (errors * weights).sum() / weights.sum()
