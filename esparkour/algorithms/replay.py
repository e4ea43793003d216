"""A fixed-size ring buffer of named tensors (rows are samples), drawn from uniformly: distillation's memory."""

from __future__ import annotations

import torch

from esparkour.algorithms.frame_store import FrameStore

BITS = "bits"  # a column dtype: flat rows of 0s and 1s (time-bin event maps), kept 8 to a byte (``FrameStore``)


class ReplayBuffer:
    """Keeps the last ``capacity`` rows written; older rows are overwritten first.

    Columns are declared by their trailing shape and dtype: frames can be stored as float16, which holds
    event counts and depth in metres closely enough, to halve the memory, and binary frames (one dimension) as
    ``BITS``, a sixteenth of it.
    """

    def __init__(
        self, capacity: int, columns: dict[str, tuple[tuple[int, ...], torch.dtype | str]], generator: torch.Generator
    ):
        if capacity < 1:
            raise ValueError(f"a replay buffer needs room for at least one row, got capacity {capacity}")
        self.data = {
            name: FrameStore(capacity, *shape, binary=True)
            if dtype == BITS
            else torch.zeros((capacity, *shape), dtype=dtype)
            for name, (shape, dtype) in columns.items()
        }
        self.capacity, self.written, self.generator = capacity, 0, generator

    def __len__(self) -> int:
        return min(self.written, self.capacity)

    def add(self, **rows: torch.Tensor) -> None:
        n = len(next(iter(rows.values())))
        index = (self.written + torch.arange(n)) % self.capacity
        for name, column in self.data.items():
            column[index] = rows[name] if isinstance(column, FrameStore) else rows[name].detach().to(column.dtype)
        self.written += n

    def sample(self, size: int) -> dict[str, torch.Tensor]:
        """``size`` rows drawn with replacement, as float32 (or the stored dtype for non-float columns; ``BITS`` as
        float32)."""
        if len(self) < 1:
            raise ValueError("the buffer holds no rows to draw from")
        oldest = self.written - len(self)
        index = (oldest + torch.randint(0, len(self), (size,), generator=self.generator)) % self.capacity
        return {
            name: column[index]
            if isinstance(column, FrameStore) or not column.is_floating_point()
            else column[index].float()
            for name, column in self.data.items()
        }
