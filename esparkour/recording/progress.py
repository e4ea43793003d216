"""Progress lines for long loops that otherwise print nothing for many minutes (phase 0's drive and fit).

A line at each tenth of the work, with the time so far and a linear estimate of what is left: phase 0 on
400000 frames drives for 13 min and fits for 25 min a pass, silent without them.
"""

from __future__ import annotations

import time
from typing import Callable


class Progress:
    """Calls ``log`` with ``label`` when ``done`` first reaches each of ``parts`` equal shares of ``total``."""

    def __init__(self, label: str, total: int, log: Callable[[str], None] = print, parts: int = 10):
        if total < 1 or parts < 1:
            raise ValueError(f"progress needs total >= 1 and parts >= 1, got {total} and {parts}")
        self.label, self.total, self.log, self.parts = label, total, log, parts
        self.reported = 0  # shares reported so far
        self.started = time.perf_counter()

    def update(self, done: int, detail: str = "") -> None:
        share = done * self.parts // self.total
        if share <= self.reported or share >= self.parts:  # the loop's own line reports the end
            return
        self.reported = share  # > 0, so done > 0
        elapsed = time.perf_counter() - self.started
        left = elapsed * (self.total - done) / done
        self.log(
            f"{self.label} {done}/{self.total} ({100 * done / self.total:.0f} %){'  ' + detail if detail else ''}"
            f"  {elapsed:.0f} s, about {left:.0f} s left"
        )
