"""Many camera frames held in memory compactly: phase 0's teacher-driven frames (``vision_pretraining``) and
distillation's replay of the student's own (``replay.ReplayBuffer``'s ``BITS`` columns).

Why: the phase-0 fit grows with the frames it sees (held-out R^2 0.09 at 12000 frames, 0.29 at 64000; session 15),
and as float16 one time-binned event frame (T x 2 x 58 x 87 values) takes 80 kB: 64000 of them held 5.2 GB. Those
values are 0 or 1 (``sensors.events.time_bins``), so as bits a frame takes 5 kB and 256000 frames fit in 1.3 GB.
Frames that are not binary (event counts, depth) are kept as float16, which holds them closely enough.
"""

from __future__ import annotations

import numpy as np
import torch


def pack_bits(frames: torch.Tensor) -> torch.Tensor:
    """Flat frames (..., size) of 0s and 1s -> uint8 (..., ceil(size / 8)), 8 values to a byte; anything else is
    refused."""
    values = frames.detach().cpu().numpy()
    bits = values.astype(bool)
    if not np.array_equal(bits, values):  # one pass: a value is 0 or 1 exactly when it equals its truth value
        raise ValueError("a binary frame store was given frames with values other than 0 and 1")
    return torch.from_numpy(np.packbits(bits, axis=-1))


def unpack_bits(packed: torch.Tensor, size: int) -> torch.Tensor:
    """``pack_bits``'s inverse, as float32 (..., size)."""
    return torch.from_numpy(np.unpackbits(packed.numpy(), axis=-1, count=size).astype(np.float32))


class FrameStore:
    """``count`` flat frames of ``size`` values; written and read by slices or index tensors (of any shape: the result
    is (*index shape, size)), read as float32.

    ``binary``: every value is 0 or 1, kept 8 to a byte (a write of anything else is refused); otherwise float16.
    """

    def __init__(self, count: int, size: int, binary: bool):
        self.size, self.binary = size, binary
        self.data = (
            torch.zeros((count, -(-size // 8)), dtype=torch.uint8)
            if binary
            else torch.zeros((count, size), dtype=torch.float16)
        )

    def __len__(self) -> int:
        return len(self.data)

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.data), self.size

    @property
    def nbytes(self) -> int:
        return self.data.numel() * self.data.element_size()

    def __setitem__(self, index: slice | torch.Tensor, frames: torch.Tensor) -> None:
        if frames.shape[-1:] != (self.size,):
            raise ValueError(f"frames of {frames.shape[-1]} values written to a store of {self.size}-value frames")
        self.data[index] = pack_bits(frames) if self.binary else frames.detach().to(torch.float16)

    def __getitem__(self, index: slice | torch.Tensor) -> torch.Tensor:
        rows = self.data[index]
        return unpack_bits(rows, self.size) if self.binary else rows.float()
