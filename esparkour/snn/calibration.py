"""Data-driven initialisation of a spiking network: scale each synaptic layer until its neurons fire at a set rate.

Why: with PyTorch's default initialisation and thresholds of 1, the ``cnn`` encoder's second and third neuron
layers do not fire at all on event frames (rate 0.0000 on 256 teacher-driven frames), so the surrogate
gradient reaching the first layers is tiny and the encoder learns slowly. The first student shipped, without phase 0,
fired at 3-12 % after 800 iterations. Scaling a layer's weight and bias by s scales its output by s, and so does any
linear layer (pooling, flattening) between it and its neurons. So each layer's s is found by bisection on
the measured rate, layer by layer from the input, the same idea as LSUV initialisation (Mishkin & Matas, 2016)
for firing rates.
"""

from __future__ import annotations

import torch
from torch import nn

from esparkour.snn.neurons import MultiStep, SpikingNeuron


def _synapse(module: nn.Module) -> nn.Module | None:
    layer = module.layer if isinstance(module, MultiStep) else module
    return layer if isinstance(layer, (nn.Conv2d, nn.Linear)) else None


def calibrate_firing(net: nn.Sequential, x: torch.Tensor, rate: float, iterations: int = 30) -> list[float]:
    """Rescale, in place, the Conv2d/Linear layer before each top-level ``SpikingNeuron`` of ``net`` so that the
    neuron fires at ``rate`` on input ``x`` ([T, B, ...]); returns the rates reached, in layer order. Layers between
    the synapse and its neurons must be linear (pooling, flattening); nested blocks are left as they are."""
    if not 0.0 < rate < 1.0:
        raise ValueError(f"a target firing rate must lie in (0, 1), got {rate}")
    reached = []
    with torch.no_grad():
        start = 0
        for i, module in enumerate(net):
            if not isinstance(module, SpikingNeuron):
                continue
            synapse_at = max((j for j in range(start, i) if _synapse(net[j]) is not None), default=None)
            if synapse_at is None:
                continue
            for j in range(start, synapse_at):
                x = net[j](x)
            drive = x
            for j in range(synapse_at, i):
                drive = net[j](drive)
            scale = _scale_for_rate(module, drive, rate, iterations)
            layer = _synapse(net[synapse_at])
            layer.weight.mul_(scale)
            if layer.bias is not None:
                layer.bias.mul_(scale)
            x = module(scale * drive)  # the rescaled layers' output: their drive is linear in the scale
            reached.append(float(x.mean()))
            start = i + 1
    return reached


def _scale_for_rate(neuron: SpikingNeuron, drive: torch.Tensor, rate: float, iterations: int) -> float:
    """The s > 0 at which ``neuron(s * drive)`` fires at ``rate`` (bisection in log s; the rate grows with s)."""

    def fired(s: float) -> float:
        return float(neuron(s * drive).mean())

    low, high = 1.0, 1.0
    while fired(high) < rate and high < 1e6:
        low, high = high, high * 2.0
    while fired(low) > rate and low > 1e-6:
        low, high = low / 2.0, low
    for _ in range(iterations):
        mid = (low * high) ** 0.5
        low, high = (mid, high) if fired(mid) < rate else (low, mid)
    return (low * high) ** 0.5
