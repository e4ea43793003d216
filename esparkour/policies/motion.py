"""The body's motion given to the vision encoder early (``student.encoder_motion``, issue #43's first candidate).

An event frame is brightness gradient times optical flow. A static point's flow is the camera's translation over the
point's depth plus a rotation term that does not depend on depth at all, so the width of an edge's band of events says
how far the edge is only to a network that knows how fast the camera moved and turned. Without this the encoder
meets the motion only in the GRU, after its maps are pooled into 32 features. Here a linear map of the motion sets a
gain and a shift for every channel of each early map, at the input of its neurons (``Encoder.map_activations``): the
same frame reads differently at another speed or in another phase of a stride.

The motion is what the student already has at each frame, from its proprioception (``MOTION_INDEX``): the IMU's
angular rate, roll and pitch, and the commanded speed. The gains start at 1 and the shifts at 0, so a student with it
acts as one without it until it learns, and it may be added to a checkpoint saved without it (``student.HEAD_KEYS``).
The energy report leaves the gains' and shifts' multiply-adds out (two per map element and step: 0.16 % of the cnn's
MACs), and NIR export leaves such an encoder out.
"""

from __future__ import annotations

import torch
from torch import nn

from esparkour.policies.encoders import INPUT_SHAPE, Encoder

# the proprioception entries (``envs.observations.proprioception``): angular rate x, y, z (scaled), roll, pitch and the
# commanded speed
MOTION_INDEX = (0, 1, 2, 3, 4, 10)
# each entry's sign in the view mirrored left to right (``vision_pretraining.mirror_frames``): the roll and yaw rates
# and the roll change sign, the pitch rate, pitch and speed do not
MIRROR_SIGN = (-1.0, 1.0, -1.0, -1.0, 1.0, 1.0)
MOTION_DIM = len(MOTION_INDEX)


def motion_of(proprio: torch.Tensor) -> torch.Tensor:
    """(B, MOTION_DIM) of proprioception vectors (B, 53)."""
    return proprio[:, list(MOTION_INDEX)]


def mirror_motion(motion: torch.Tensor) -> torch.Tensor:
    """The motion (B, MOTION_DIM) that the mirrored view was seen with."""
    return motion * motion.new_tensor(MIRROR_SIGN)


def map_channels(encoder: Encoder, in_channels: int, timesteps: int) -> list[int]:
    """The channels of the input of each of ``encoder.map_activations``, found by one forward of a blank frame (in eval
    mode, so that a batch norm's running statistics do not see it)."""
    seen: list[int] = []
    hooks = [
        encoder.net[i].register_forward_pre_hook(lambda _module, args: seen.append(args[0].shape[2]))
        for i in encoder.map_activations
    ]
    training = encoder.training
    encoder.eval()
    try:
        with torch.no_grad():
            encoder(torch.zeros(timesteps, 1, in_channels, *INPUT_SHAPE[1:]))
    finally:
        encoder.train(training)
        for hook in hooks:
            hook.remove()
    return seen


class MotionModulation(nn.Module):
    """Motion (B, MOTION_DIM) -> a (gain, shift) pair (B, C) for each early map of C channels, gain 1 and shift 0 to
    start with."""

    def __init__(self, channels: list[int]):
        super().__init__()
        if not channels:
            raise ValueError("student.encoder_motion=true needs an encoder with activations on spatial maps")
        self.layers = nn.ModuleList(nn.Linear(MOTION_DIM, 2 * c) for c in channels)
        for layer in self.layers:
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)

    def forward(self, motion: torch.Tensor) -> list[tuple[torch.Tensor, torch.Tensor]]:
        pairs = []
        for layer in self.layers:
            gain, shift = layer(motion).chunk(2, -1)
            pairs.append((1.0 + gain, shift))
        return pairs
