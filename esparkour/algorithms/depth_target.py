"""A dense target for phase 0: the camera's true depth image, predicted from the encoder's last spatial map.

Why (issue #43): a frame gives the scandot probe 41 numbers in view to learn from, and the campaign's held-out fit of
them grew ever more slowly with frames (R^2 0.43 at 0.4 M frames, 0.48 at 1 M; hurdles still below a constant guess).
The simulator renders the true depth of every pixel for free, so a head on the encoder's last map before it is
flattened, asked for that depth too, hands the convolutions hundreds of numbers a frame about the terrain's shape.
The head is a 1x1 convolution, a linear read of each map cell into ``upscale`` x ``upscale`` depth pixels: the map
must itself carry the depth, not a deeper head. It trains in phase 0 only, beside the scandot probe, and is dropped
with it: the student's weights keep their shape, so every later stage runs as before.

Depth is scaled by the camera's ``max_depth`` (what a pixel that sees nothing reads) to [0, 1] and average-pooled from
the camera's 58 x 87 pixels to the head's grid.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from esparkour.policies.encoders import INPUT_SHAPE, Encoder, flatten_index

UPSCALE = 3  # depth pixels per map cell along each axis (at most): the cnn's 8 x 13 map predicts 24 x 39 pixels


@contextmanager
def spatial_map(encoder: Encoder):
    """While open, each forward of ``encoder`` leaves its last spatial map, averaged over time steps (B, C, H, W), in
    the yielded dict's ``"map"``."""
    seen: dict[str, torch.Tensor] = {}
    hook = encoder.net[flatten_index(encoder.net)].register_forward_pre_hook(
        lambda _module, args: seen.__setitem__("map", args[0].mean(0))
    )
    try:
        yield seen
    finally:
        hook.remove()


class DepthHead(nn.Module):
    """The encoder's last map (B, C, H, W) -> depth scaled to [0, 1] on an (H * s, W * s) grid."""

    def __init__(self, channels: int, map_shape: tuple[int, int]):
        super().__init__()
        h, w = map_shape
        self.upscale = max(1, min(UPSCALE, INPUT_SHAPE[1] // h, INPUT_SHAPE[2] // w))
        self.grid = (h * self.upscale, w * self.upscale)
        self.read = nn.Conv2d(channels, self.upscale**2, 1)
        self.shuffle = nn.PixelShuffle(self.upscale)

    def forward(self, feature_map: torch.Tensor) -> torch.Tensor:
        return self.shuffle(self.read(feature_map))[:, 0]


def build_depth_head(encoder: Encoder, in_channels: int, timesteps: int) -> DepthHead:
    """A head sized to ``encoder``'s last map, found by one forward of a blank frame (in eval mode, so that a batch
    norm's running statistics do not see it)."""
    training = encoder.training
    encoder.eval()
    with spatial_map(encoder) as seen, torch.no_grad():
        encoder(torch.zeros(timesteps, 1, in_channels, *INPUT_SHAPE[1:]))
    encoder.train(training)
    _, channels, h, w = seen["map"].shape
    return DepthHead(channels, (h, w))


def depth_target(depth: torch.Tensor, grid: tuple[int, int], max_depth: float) -> torch.Tensor:
    """Flat true depth images (B, 58 * 87) in metres -> (B, *grid) in [0, 1], average-pooled to the head's grid."""
    image = depth.reshape(len(depth), 1, *INPUT_SHAPE[1:]).clamp(0.0, max_depth) / max_depth
    return F.adaptive_avg_pool2d(image, grid)[:, 0]


class DepthTarget:
    """Phase 0's depth head with its own optimiser (a resumed phase 0 that had none starts one) and the mean of its
    loss since it was last read."""

    def __init__(
        self, encoder: Encoder, in_channels: int, timesteps: int, weight: float, learning_rate: float, max_depth: float
    ):
        self.head = build_depth_head(encoder, in_channels, timesteps)
        self.optimizer = torch.optim.Adam(self.head.parameters(), lr=learning_rate)
        self.weight, self.max_depth = weight, max_depth
        self.resumed = False  # loaded from a saved state (else it starts anew)
        self._last, self._sum, self._steps = 0.0, 0.0, 0

    @property
    def grid(self) -> tuple[int, int]:
        return self.head.grid

    def __str__(self) -> str:
        return (
            f"depth target on a {self.grid[0]} x {self.grid[1]} grid at weight {self.weight:g}, its head "
            f"{'resumed' if self.resumed else 'new'}"
        )

    def targets(self, depth: np.ndarray) -> torch.Tensor:
        """A render's flat true depth (B, 58 * 87) in metres as the head's targets (B, *grid)."""
        return depth_target(torch.from_numpy(depth), self.grid, self.max_depth)

    def loss(self, feature_map: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
        """The weighted squared error of the head's depth from ``feature_map`` (``spatial_map``'s) against
        ``targets``."""
        error = ((self.head(feature_map) - targets) ** 2).mean()
        self._last = error.item()
        return self.weight * error

    def zero_grad(self) -> None:
        self.optimizer.zero_grad(set_to_none=True)

    def step(self) -> None:
        self.optimizer.step()
        self._sum, self._steps = self._sum + self._last, self._steps + 1

    def mean_loss(self) -> float:
        """The mean unweighted error of the steps since the last call (NaN without any)."""
        mean = self._sum / self._steps if self._steps else math.nan
        self._sum, self._steps = 0.0, 0
        return mean

    def state_dict(self) -> dict:
        return {"depth_head": self.head.state_dict(), "depth_optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        """Go on from a phase-0 state that holds a head; one without keeps this new head."""
        if "depth_head" in state:
            self.head.load_state_dict(state["depth_head"])
            self.optimizer.load_state_dict(state["depth_optimizer"])
            self.resumed = True
