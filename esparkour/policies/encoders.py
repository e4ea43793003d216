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
  A convolution followed by an average pooling is one strided convolution, so ``Encoder`` runs each
  such pair as one (``conv_then_avgpool``): the same linear map. The pairs took 84 % of the spiking
  encoder's training step on this CPU; fused, it trains 2.7x faster (``bench/student_latency.py``).
* ``cnn_wide``: the cnn at twice its channels and hidden units (conv5x5(64), conv3x3(128), FC 256; 3.49 M
  parameters, 8.96e7 MACs), the wider cnn an encoder comparison sets against it.
* ``resnet18``: ResNet-18 (7x7/2 stem, 4 stages of 2 basic blocks, global average pool); as an SNN
  a spiking ResNet whose blocks spike after the residual add, so every conv after the stem sees
  binary input. 2.035e8 MACs on 2 x 58 x 87, 8.00e6 of them in the stem.
"""

from __future__ import annotations

from typing import Callable

import torch
import torch.nn.functional as F
from torch import nn

from esparkour.snn.config import NeuronConfig
from esparkour.snn.neurons import MultiStep, SpikingNeuron

INPUT_SHAPE = (2, 58, 87)


def activation_factory(neuron: NeuronConfig | None) -> Callable[[], nn.Module]:
    """ELU for an ANN, a spiking neuron layer for an SNN."""
    if neuron is None:
        return lambda: MultiStep(nn.ELU())
    return lambda: SpikingNeuron(neuron)


def _fusable(conv: nn.Module, pool: nn.Module) -> bool:
    """A plain convolution (stride 1, no padding) followed by a non-overlapping average pooling."""
    return (
        isinstance(conv, nn.Conv2d)
        and isinstance(pool, nn.AvgPool2d)
        and conv.stride == (1, 1)
        and conv.padding == (0, 0)
        and conv.dilation == (1, 1)
        and conv.groups == 1
        and isinstance(pool.kernel_size, int)
        and pool.stride == pool.kernel_size
        and pool.padding == 0
        and not pool.ceil_mode
    )


def conv_then_avgpool(conv: nn.Conv2d, k: int, x: torch.Tensor) -> torch.Tensor:
    """avg_pool(conv(x), k) as one convolution of stride k whose kernel is conv's smoothed by a k x k box.

    The pooling's floor drops the same trailing rows and columns the strided convolution never reaches.
    """
    out_c, in_c, kh, kw = conv.weight.shape
    box = torch.full((1, 1, k, k), 1.0 / (k * k), dtype=conv.weight.dtype)
    kernel = F.conv2d(F.pad(conv.weight.reshape(out_c * in_c, 1, kh, kw), (k - 1,) * 4), box)
    return F.conv2d(x, kernel.reshape(out_c, in_c, kh + k - 1, kw + k - 1), conv.bias, stride=k)


def is_activation(module: nn.Module) -> bool:
    """A layer ``activation_factory`` makes: a spiking neuron layer or a multi-step ELU."""
    return isinstance(module, SpikingNeuron) or (isinstance(module, MultiStep) and isinstance(module.layer, nn.ELU))


def flatten_index(net: nn.Sequential) -> int:
    """The position in an encoder's ``net`` of the layer that ends its spatial maps (a Flatten or a global pooling)."""
    for i, module in enumerate(net):
        if isinstance(module, MultiStep) and isinstance(module.layer, (nn.Flatten, nn.AdaptiveAvgPool2d)):
            return i
    raise ValueError("this encoder has no spatial map: its net holds no Flatten or global pool")


class Encoder(nn.Module):
    """A vision encoder: a Sequential ``net`` over [T, B, C, H, W] (NIR export and the energy meter walk it) and its
    feature size. ``forward`` runs each convolution + average pooling pair of ``net`` as one strided convolution,
    except where the convolution carries hooks (the energy meter), which then sees the layers as defined.

    ``map_activations`` are the positions in ``net`` of the activations on spatial maps (before the flatten, outside
    residual blocks): where ``forward``'s ``modulation`` scales and shifts each channel's input."""

    def __init__(self, net: nn.Sequential, out_dim: int):
        super().__init__()
        self.net, self.out_dim = net, out_dim
        layers = [
            m.layer if isinstance(m, MultiStep) else None for m in net
        ]  # only MultiStep layers fold T into the batch
        self._fused = {i for i in range(len(layers) - 1) if _fusable(layers[i], layers[i + 1])}
        self.map_activations = tuple(i for i in range(flatten_index(net)) if is_activation(net[i]))

    def forward(
        self, x: torch.Tensor, modulation: list[tuple[torch.Tensor, torch.Tensor]] | None = None
    ) -> torch.Tensor:
        """[T, B, C, H, W] -> [T, B, out_dim]. ``modulation``, if given, holds a (gain, shift) pair (B, C) per
        ``map_activations``, applied to that activation's input, channel by channel, at every step."""
        i, modulated = 0, iter(modulation or ())
        while i < len(self.net):
            if modulation is not None and i in self.map_activations:
                gain, shift = next(modulated)
                x = x * gain[None, :, :, None, None] + shift[None, :, :, None, None]
            conv = self.net[i].layer if i in self._fused else None
            if conv is not None and not (conv._forward_hooks or conv._forward_pre_hooks):
                t, b = x.shape[:2]
                y = conv_then_avgpool(conv, self.net[i + 1].layer.kernel_size, x.flatten(0, 1))
                x, i = y.reshape(t, b, *y.shape[1:]), i + 2
            else:
                x, i = self.net[i](x), i + 1
        return x


def ep_backbone(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    """``mlp``: Extreme Parkour's DepthOnlyFCBackbone58x87 with 2 input channels."""
    return Encoder(
        nn.Sequential(
            MultiStep(nn.Conv2d(in_channels, 32, 5)),
            act(),
            MultiStep(nn.MaxPool2d(2, 2)),
            MultiStep(nn.Conv2d(32, 64, 3)),
            act(),
            MultiStep(nn.Flatten()),
            MultiStep(nn.Linear(64 * 25 * 39, 128)),
            act(),
            MultiStep(nn.Linear(128, out_dim)),
        ),
        out_dim,
    )


def pooled_backbone(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2, width: int = 1) -> Encoder:
    """``cnn``: the backbone's convolutions with average pooling before each nonlinearity; ``width`` multiplies its
    channels and hidden units (``cnn_wide``: 2, 3.5 M parameters against 0.88 M)."""
    c1, c2, hidden = 32 * width, 64 * width, 128 * width
    return Encoder(
        nn.Sequential(
            MultiStep(nn.Conv2d(in_channels, c1, 5)),
            MultiStep(nn.AvgPool2d(2)),
            act(),  # 54 x 83 -> 27 x 41
            MultiStep(nn.Conv2d(c1, c2, 3)),
            MultiStep(nn.AvgPool2d(3)),
            act(),  # 25 x 39 -> 8 x 13
            MultiStep(nn.Flatten()),
            MultiStep(nn.Linear(c2 * 8 * 13, hidden)),
            act(),
            MultiStep(nn.Linear(hidden, out_dim)),
        ),
        out_dim,
    )


def wide_pooled_backbone(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    """``cnn_wide``: ``cnn`` at twice the channels and hidden units."""
    return pooled_backbone(out_dim, act, in_channels, width=2)


class BasicBlock(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int, act: Callable[[], nn.Module]):
        super().__init__()
        self.body = nn.Sequential(
            MultiStep(nn.Conv2d(cin, cout, 3, stride, 1, bias=False)),
            MultiStep(nn.BatchNorm2d(cout)),
            act(),
            MultiStep(nn.Conv2d(cout, cout, 3, 1, 1, bias=False)),
            MultiStep(nn.BatchNorm2d(cout)),
        )
        self.shortcut = (
            nn.Identity()
            if stride == 1 and cin == cout
            else nn.Sequential(MultiStep(nn.Conv2d(cin, cout, 1, stride, bias=False)), MultiStep(nn.BatchNorm2d(cout)))
        )
        self.out = act()  # spike after the add: the next block's convs see binary input

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(x) + self.shortcut(x))


def resnet18(out_dim: int, act: Callable[[], nn.Module], in_channels: int = 2) -> Encoder:
    layers: list[nn.Module] = [
        MultiStep(nn.Conv2d(in_channels, 64, 7, 2, 3, bias=False)),
        MultiStep(nn.BatchNorm2d(64)),
        act(),
        MultiStep(nn.MaxPool2d(3, 2, 1)),
    ]
    cin = 64
    for cout, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
        layers += [BasicBlock(cin, cout, stride, act), BasicBlock(cout, cout, 1, act)]
        cin = cout
    layers += [MultiStep(nn.AdaptiveAvgPool2d(1)), MultiStep(nn.Flatten()), MultiStep(nn.Linear(512, out_dim))]
    return Encoder(nn.Sequential(*layers), out_dim)


BUILDERS: dict[str, Callable[..., Encoder]] = {
    "mlp": ep_backbone,
    "cnn": pooled_backbone,
    "cnn_wide": wide_pooled_backbone,
    "resnet18": resnet18,
}


def build_encoder(name: str, out_dim: int, neuron: NeuronConfig | None, in_channels: int = 2) -> Encoder:
    """An encoder mapping [T, B, C, 58, 87] to [T, B, out_dim]; ``neuron=None`` builds the ANN."""
    if name not in BUILDERS:
        raise ValueError(f"encoder={name!r}; choose from {list(BUILDERS)}")
    return BUILDERS[name](out_dim, activation_factory(neuron), in_channels)
