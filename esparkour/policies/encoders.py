"""Vision encoders on 2 x 58 x 87 event frames, each buildable as an ANN or as an SNN (the ``encoder`` group).

Both kinds run on [T, B, C, H, W] tensors (T = 1 for an ANN): stateless layers fold time into the
batch (``MultiStep``), and the activation is either ELU (ANN) or an IF/LIF neuron layer (SNN). So
the ANN and the SNN of one encoder are the same network with a different nonlinearity, which is
what the energy comparison needs.

* ``mlp`` (the paper's "MLP (8.01 M)" row) = Extreme Parkour's depth backbone: conv5x5(32) ->
  maxpool2 -> conv3x3(64) -> FC 128 -> 32; 3.31e7 MACs on 2 x 58 x 87.
* ``cnn``, the CPU default: the same convolutions with average pooling *before* each nonlinearity
  (conv5x5(32) -> avgpool2 -> act -> conv3x3(64) -> avgpool3 -> act -> FC 128 -> 32). The mlp's FC
  62400 -> 128 holds 8 M of its 8.01 M weights, and its neurons on the full-size conv maps took half
  of a distillation step; here the FC has 6656 inputs (0.88 M parameters in all, 2.60e7 MACs) and
  the neurons see 4x and 9x smaller maps. Pooling is linear, so it stays NIR-expressible (AvgPool2d).
* ``resnet18``: ResNet-18 (7x7/2 stem, 4 stages of 2 basic blocks, global average pool); as an SNN
  a spiking ResNet whose blocks spike after the residual add, so every conv after the stem sees
  binary input. 2.035e8 MACs on 2 x 58 x 87, 8.00e6 of them in the stem.
"""

from __future__ import annotations

from typing import Callable

import torch
from torch import nn

from esparkour.snn.neurons import MultiStep, NeuronConfig, SpikingNeuron

INPUT_SHAPE = (2, 58, 87)


def activation_factory(neuron: NeuronConfig | None) -> Callable[[], nn.Module]:
    """ELU for an ANN, a spiking neuron layer for an SNN."""
    if neuron is None:
        return lambda: MultiStep(nn.ELU())
    return lambda: SpikingNeuron(neuron)


class Encoder(nn.Module):
    """A vision encoder: a Sequential ``net`` over [T, B, C, H, W] (NIR export walks it) and its feature size."""

    def __init__(self, net: nn.Sequential, out_dim: int):
        super().__init__()
        self.net, self.out_dim = net, out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def ep_backbone(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    """``mlp``: Extreme Parkour's DepthOnlyFCBackbone58x87 with 2 input channels."""
    return Encoder(nn.Sequential(
        MultiStep(nn.Conv2d(in_channels, 32, 5)), act(),
        MultiStep(nn.MaxPool2d(2, 2)),
        MultiStep(nn.Conv2d(32, 64, 3)), act(),
        MultiStep(nn.Flatten()),
        MultiStep(nn.Linear(64 * 25 * 39, 128)), act(),
        MultiStep(nn.Linear(128, out_dim)),
    ), out_dim)


def pooled_backbone(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    """``cnn``: the backbone's convolutions with average pooling before each nonlinearity."""
    return Encoder(nn.Sequential(
        MultiStep(nn.Conv2d(in_channels, 32, 5)), MultiStep(nn.AvgPool2d(2)), act(),  # 54 x 83 -> 27 x 41
        MultiStep(nn.Conv2d(32, 64, 3)), MultiStep(nn.AvgPool2d(3)), act(),  # 25 x 39 -> 8 x 13
        MultiStep(nn.Flatten()),
        MultiStep(nn.Linear(64 * 8 * 13, 128)), act(),
        MultiStep(nn.Linear(128, out_dim)),
    ), out_dim)


class BasicBlock(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int, act: Callable[[], nn.Module]):
        super().__init__()
        self.body = nn.Sequential(
            MultiStep(nn.Conv2d(cin, cout, 3, stride, 1, bias=False)), MultiStep(nn.BatchNorm2d(cout)), act(),
            MultiStep(nn.Conv2d(cout, cout, 3, 1, 1, bias=False)), MultiStep(nn.BatchNorm2d(cout)),
        )
        self.shortcut = nn.Identity() if stride == 1 and cin == cout else nn.Sequential(
            MultiStep(nn.Conv2d(cin, cout, 1, stride, bias=False)), MultiStep(nn.BatchNorm2d(cout)))
        self.out = act()  # spike after the add: the next block's convs see binary input

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(x) + self.shortcut(x))


def resnet18(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    layers: list[nn.Module] = [MultiStep(nn.Conv2d(in_channels, 64, 7, 2, 3, bias=False)), MultiStep(nn.BatchNorm2d(64)), act(),
                               MultiStep(nn.MaxPool2d(3, 2, 1))]
    cin = 64
    for cout, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
        layers += [BasicBlock(cin, cout, stride, act), BasicBlock(cout, cout, 1, act)]
        cin = cout
    layers += [MultiStep(nn.AdaptiveAvgPool2d(1)), MultiStep(nn.Flatten()), MultiStep(nn.Linear(512, out_dim))]
    return Encoder(nn.Sequential(*layers), out_dim)


BUILDERS: dict[str, Callable[..., Encoder]] = {"mlp": ep_backbone, "cnn": pooled_backbone, "resnet18": resnet18}


def build_encoder(name: str, out_dim: int, neuron: NeuronConfig | None, in_channels: int = 2) -> Encoder:
    """An encoder mapping [T, B, C, 58, 87] to [T, B, out_dim]; ``neuron=None`` builds the ANN."""
    if name not in BUILDERS:
        raise ValueError(f"encoder={name!r}; choose from {list(BUILDERS)}")
    return BUILDERS[name](out_dim, activation_factory(neuron), in_channels)
