"""Surrogate gradients: the forward pass is a Heaviside step, the backward pass a smooth stand-in."""

from __future__ import annotations

import math

import torch

from esparkour.snn.config import SURROGATES


def slope(x: torch.Tensor, kind: str, alpha: float) -> torch.Tensor:
    """The surrogate's derivative at ``x``: the gradient a spike passes back in place of the step's."""
    if kind == "sigmoid":  # d/dx sigmoid(a x)
        s = torch.sigmoid(alpha * x)
        return alpha * s * (1 - s)
    return alpha / 2 / (1 + (math.pi / 2 * alpha * x) ** 2)  # atan: d/dx (1/pi) atan(pi/2 a x)


class _Spike(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor, alpha: float, kind: str) -> torch.Tensor:
        ctx.save_for_backward(x)
        ctx.alpha, ctx.kind = alpha, kind
        return (x >= 0).to(x.dtype)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        (x,) = ctx.saved_tensors
        return grad * slope(x, ctx.kind, ctx.alpha), None, None


def spike(x: torch.Tensor, kind: str = "sigmoid", alpha: float | None = None) -> torch.Tensor:
    """Heaviside(x) with the ``kind`` surrogate gradient (``alpha`` defaults to spikingjelly's)."""
    if kind not in SURROGATES:
        raise ValueError(f"surrogate {kind!r}; choose from {list(SURROGATES)}")
    return _Spike.apply(x, SURROGATES[kind] if alpha is None else alpha, kind)
