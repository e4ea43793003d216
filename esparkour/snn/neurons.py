"""Integrate-and-fire neurons over T time steps (tensors [T, B, ...]), the ``neuron`` Hydra group.

    H[t] = v_reset + beta * (V[t-1] - v_reset) + gamma * X[t]     (LIF; IF is beta = 1, gamma = 1)
    S[t] = Heaviside(H[t] - v_threshold)
    V[t] = H[t] - S[t] * (H[t] - v_reset)      hard reset   (v_reset is a number)
    V[t] = H[t] - S[t] * v_threshold           soft reset   (soft_reset = true)

With v_reset = 0 this is the paper's V[n] = beta V[n-1] + gamma I[n], and spikingjelly's
LIFNode(tau, decay_input=True) is beta = 1 - 1/tau, gamma = 1/tau.
"""

from __future__ import annotations

from contextlib import contextmanager

import torch
from torch import nn

from esparkour.snn import kernels
from esparkour.snn.config import NeuronConfig
from esparkour.snn.surrogate import slope, spike


class SpikingNeuron(nn.Module):
    """Multi-step IF/LIF layer: [T, B, ...] currents in, [T, B, ...] binary spikes out.

    ``last_membrane`` keeps V of the final step, for a non-spiking readout.
    """

    def __init__(self, cfg: NeuronConfig):
        super().__init__()
        self.cfg = cfg
        self.beta = 1.0 if cfg.kind == "if" else cfg.beta
        self.gamma = 1.0 if cfg.kind == "if" else cfg.gamma
        self.last_membrane: torch.Tensor | None = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        c = self.cfg
        if c.detach_reset:
            spikes, v = _MultiStepNeuron.apply(
                x, self.beta, self.gamma, c.v_threshold, c.v_reset, c.soft_reset, c.surrogate, c.surrogate_alpha
            )
            self.last_membrane = v
            return spikes
        v = torch.full_like(x[0], c.v_reset)
        out = []
        for t in range(x.shape[0]):
            h = c.v_reset + self.beta * (v - c.v_reset) + self.gamma * x[t]
            s = spike(h - c.v_threshold, c.surrogate, c.surrogate_alpha)
            s_reset = s.detach() if c.detach_reset else s
            v = h - s_reset * c.v_threshold if c.soft_reset else h - s_reset * (h - c.v_reset)
            out.append(s)
        self.last_membrane = v
        return torch.stack(out)

    def extra_repr(self) -> str:
        return f"kind={self.cfg.kind}, v_threshold={self.cfg.v_threshold}, beta={self.beta}, gamma={self.gamma}"


class _MultiStepNeuron(torch.autograd.Function):
    """All T steps of a detach-reset neuron in one autograd node.

    The generic loop above keeps about six intermediates per step for autograd; here the forward
    keeps only H[t] and S[t], and the backward runs BPTT by hand:
        dL/dH[t] = dL/dS[t] * sg'(H[t] - v_th) + dL/dV[t] * dV[t]/dH[t]
        dV[t]/dH[t] = 1 - S[t] (hard reset) or 1 (soft reset);  dL/dV[t-1] = beta dL/dH[t];  dL/dX[t] = gamma dL/dH[t]
    which is what autograd computes for the loop (checked against spikingjelly in the tests). On a contiguous
    float32 CPU tensor both passes run fused in ``snn.kernels``, the backward computing the surrogate's slope in its
    pass.
    """

    @staticmethod
    def forward(ctx, x, beta, gamma, v_threshold, v_reset, soft_reset, surrogate, alpha):
        ctx.params = (beta, gamma, v_threshold, soft_reset, surrogate, alpha)
        ctx.fused, ctx.shape = _fusable(x), x.shape
        if ctx.fused:  # the same arithmetic in one numba pass a step (``snn.kernels``)
            flat = x.detach().reshape(x.shape[0], -1)
            s_all, h_all, v = torch.empty_like(flat), torch.empty_like(flat), torch.empty_like(flat[0])
            kernels.neuron_forward(
                flat.numpy(), beta, gamma, v_threshold, v_reset, soft_reset, s_all.numpy(), h_all.numpy(), v.numpy()
            )
            ctx.save_for_backward(h_all, s_all)
            return s_all.reshape(x.shape), v.reshape(x.shape[1:])
        v = torch.full_like(x[0], v_reset)
        h_all, s_all = torch.empty_like(x), torch.empty_like(x)
        for t in range(x.shape[0]):
            h = v_reset + beta * (v - v_reset) + gamma * x[t]
            s = (h >= v_threshold).to(x.dtype)
            v = h - s * v_threshold if soft_reset else h - s * (h - v_reset)
            h_all[t], s_all[t] = h, s
        ctx.save_for_backward(h_all, s_all)
        return s_all, v

    @staticmethod
    def backward(ctx, grad_s, grad_v_last):
        h_all, s_all = ctx.saved_tensors
        beta, gamma, v_threshold, soft_reset, surrogate, alpha = ctx.params
        if ctx.fused:
            grad_s = grad_s.reshape(h_all.shape).contiguous()
            grad_v = torch.zeros_like(h_all[0]) if grad_v_last is None else grad_v_last.reshape(-1).clone()
            grad_x = torch.empty_like(h_all)
            kernels.neuron_backward(
                grad_s.numpy(),
                grad_v.numpy(),
                s_all.numpy(),
                h_all.numpy(),
                beta,
                gamma,
                v_threshold,
                soft_reset,
                surrogate == "sigmoid",
                alpha,
                grad_x.numpy(),
            )
            return grad_x.reshape(ctx.shape), None, None, None, None, None, None, None
        sg = slope(h_all - v_threshold, surrogate, alpha)
        grad_x = torch.empty_like(h_all)
        grad_v = grad_v_last if grad_v_last is not None else torch.zeros_like(h_all[0])
        for t in range(h_all.shape[0] - 1, -1, -1):
            grad_h = grad_s[t] * sg[t] + (grad_v if soft_reset else grad_v * (1 - s_all[t]))
            grad_x[t] = gamma * grad_h
            grad_v = beta * grad_h
        return grad_x, None, None, None, None, None, None, None


FUSED_KERNELS = True  # False: every neuron runs the torch loop (``fused_kernels``)


@contextmanager
def fused_kernels(enabled: bool):
    """Run the neurons in ``snn.kernels`` (True) or in the torch loop (False) inside the block: what
    bench/student_latency.py and the tests compare."""
    global FUSED_KERNELS
    before, FUSED_KERNELS = FUSED_KERNELS, enabled
    try:
        yield
    finally:
        FUSED_KERNELS = before


def _fusable(x: torch.Tensor) -> bool:
    """Whether ``snn.kernels`` runs the neuron on ``x``: a contiguous float32 CPU tensor, unless switched off."""
    return FUSED_KERNELS and x.device.type == "cpu" and x.dtype == torch.float32 and x.is_contiguous()


class MultiStep(nn.Module):
    """Run a stateless layer on [T, B, ...] by folding time into the batch ([T*B, ...])."""

    def __init__(self, layer: nn.Module):
        super().__init__()
        self.layer = layer

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        t, b = x.shape[:2]
        y = self.layer(x.flatten(0, 1))
        return y.reshape(t, b, *y.shape[1:])
