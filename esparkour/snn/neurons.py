"""Integrate-and-fire neurons over T time steps (tensors [T, B, ...]), the ``neuron`` Hydra group.

    H[t] = v_reset + beta * (V[t-1] - v_reset) + gamma * X[t]     (LIF; IF is beta = 1, gamma = 1)
    S[t] = Heaviside(H[t] - v_threshold)
    V[t] = H[t] - S[t] * (H[t] - v_reset)      hard reset   (v_reset is a number)
    V[t] = H[t] - S[t] * v_threshold           soft reset   (soft_reset = true)

With v_reset = 0 this is the paper's V[n] = beta V[n-1] + gamma I[n], and spikingjelly's
LIFNode(tau, decay_input=True) is beta = 1 - 1/tau, gamma = 1/tau.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from esparkour.snn.surrogate import spike


@dataclass
class NeuronConfig:
    kind: str = "if"  # if | lif
    v_threshold: float = 1.0
    v_reset: float = 0.0
    soft_reset: bool = False
    beta: float = 0.5  # LIF leak factor (tau = 2)
    gamma: float = 0.5  # LIF input gain
    surrogate: str = "sigmoid"  # sigmoid | atan
    surrogate_alpha: float = 4.0
    detach_reset: bool = True


class SpikingNeuron(nn.Module):
    """Multi-step IF/LIF layer: [T, B, ...] currents in, [T, B, ...] binary spikes out.

    ``last_membrane`` keeps V of the final step, for a non-spiking readout.
    """

    def __init__(self, cfg: NeuronConfig):
        super().__init__()
        if cfg.kind not in ("if", "lif"):
            raise ValueError(f"neuron.kind={cfg.kind!r}; choose 'if' or 'lif'")
        if cfg.v_reset >= cfg.v_threshold:
            raise ValueError(f"neuron.v_reset ({cfg.v_reset}) must lie below neuron.v_threshold ({cfg.v_threshold})")
        self.cfg = cfg
        self.beta = 1.0 if cfg.kind == "if" else cfg.beta
        self.gamma = 1.0 if cfg.kind == "if" else cfg.gamma
        self.last_membrane: torch.Tensor | None = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        c = self.cfg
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


class MultiStep(nn.Module):
    """Run a stateless layer on [T, B, ...] by folding time into the batch ([T*B, ...])."""

    def __init__(self, layer: nn.Module):
        super().__init__()
        self.layer = layer

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        t, b = x.shape[:2]
        y = self.layer(x.flatten(0, 1))
        return y.reshape(t, b, *y.shape[1:])
