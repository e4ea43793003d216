"""The recordings' config keys (``record``): a plain dataclass that imports nothing heavy.

Why apart from the recorder: the command line reads every stage's keys before it loads anything heavy, so it answers
at once. Each field's trailing comment is its meaning, shown by ``esparkour STAGE --help`` and in
docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class RecordConfig:
    """Recordings (``recording/recorder.py``). See docs/recordings.md."""

    mcap: bool = False  # write MCAP recordings (Foxglove)
    rerun: bool = False  # write Rerun `.rrd` recordings
    robots: int = 1  # robots to record, one per terrain type first (0: none)
    flush_every: int = 50  # recorded steps between flushes: the most a killed run can lose
    every_steps: int = 1  # record every Nth policy step (camera frames and episode ends always)
    every_iterations: int = 100  # training: record one rollout every N iterations
    steps: int = 500  # training: policy steps per recorded rollout
