"""A fixed-size ring buffer of named tensors (rows are samples), drawn from uniformly: distillation's memory.

Rows drawn one by one, or as windows of rows a fixed stride apart: when every write adds one row per robot
(``stride`` rows), a window is one robot's consecutive entries, in time order.
"""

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

    def __init__(self, capacity: int, columns: dict[str, tuple[tuple[int, ...], torch.dtype | str]], generator: torch.Generator):
        if capacity < 1:
            raise ValueError(f"a replay buffer needs room for at least one row, got capacity {capacity}")
        self.data = {name: FrameStore(capacity, *shape, binary=True) if dtype == BITS else torch.zeros((capacity, *shape), dtype=dtype)
                     for name, (shape, dtype) in columns.items()}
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
        """``size`` rows drawn with replacement, as float32 (or the stored dtype for non-float columns)."""
        return {name: column[0] for name, column in self.sample_windows(size, 1, 1).items()}

    def windows_held(self, length: int, stride: int) -> int:
        """How many distinct windows of ``length`` rows ``stride`` apart the buffer holds now."""
        return max(0, len(self) - (length - 1) * stride)

    def sample_windows(self, size: int, length: int, stride: int) -> dict[str, torch.Tensor]:
        """``size`` windows drawn with replacement, each ``length`` rows ``stride`` apart in the order written:
        columns [length, size, ...], as float32 (or the stored dtype for non-float columns; ``BITS`` as float32)."""
        held = self.windows_held(length, stride)
        if held < 1:
            raise ValueError(f"the buffer holds {len(self)} rows: too few for a window of {length} rows {stride} apart")
        oldest = self.written - len(self)
        start = oldest + torch.randint(0, held, (size,), generator=self.generator)
        index = (start[None] + stride * torch.arange(length)[:, None]) % self.capacity
        return {name: column[index] if isinstance(column, FrameStore) or not column.is_floating_point() else column[index].float()
                for name, column in self.data.items()}
