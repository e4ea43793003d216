"""The student's config keys (``student``): a plain dataclass that imports nothing heavy, with the values they take.

Why apart from the student: the command line reads every stage's keys, and refuses a bad one, before it loads torch,
so it answers at once. Each field's trailing comment (or the string below it) is its meaning, shown by
``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, make_dataclass
from typing import List, Optional, get_type_hints

STUDENTS = ("event_snn", "event_ann", "depth_ann")
# what ``evaluate.student_oracle`` may hand a student in place of its estimates (``student_policy.StudentPolicy``)
ORACLES = ("none", "yaw", "yaw_scandots", "yaw_view_scandots", "track_axis")


@dataclass
class StudentConfig:
    """The distilled student (``policies/student.py``), set by the ``student`` and ``encoder`` groups. See
    docs/students-and-distillation.md."""

    name: str = "event_snn"  # student name (`event_snn`, `event_ann`, `depth_ann`; set by the `student` group)
    encoder: str = "cnn"  # vision encoder: `cnn`, `cnn_wide`, `mlp` or `resnet18` (set by the `encoder` group)
    input: str = "events"  # camera input: `events` or `depth`
    # counts: the 100 ms count frame, repeated over T (the stem is an analog MAC layer);
    # time_bins: T binary event maps, one per time bin (spiking students only; the stem sees spikes)
    input_coding: str = "counts"
    """`counts`: the 100 ms count frame repeated over T; `time_bins`: T binary event maps (spiking students)"""
    spiking: bool = True  # spiking encoder and actor (false: ANN with ELU)
    feature_dim: int = 32  # encoder output features
    # Why: an event band's width tells an edge's distance only given the camera's speed and turn, which the encoder
    # otherwise meets only in the GRU, after pooling. Its gains start at 1 and shifts at 0, so it may be added to a
    # checkpoint saved without it
    encoder_motion: bool = False
    """the IMU's rates, roll, pitch and the commanded speed scale and shift each early map's channels
    (`policies/motion.py`)"""
    hidden: int = 512  # GRU size
    latent_dim: int = 132  # latent size: 132, the teacher's scandot count, when `scan_weight` > 0
    actor_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])  # actor MLP layer sizes
    yaw_weight: float = 1.0  # weight of the yaw loss: L = L_action + yaw_weight L_yaw + scan_weight L_scan
    scan_weight: float = 1.0  # weight of the scandot loss (0: the paper's free latent)
    heading: bool = True  # the GRU reads the IMU heading and the yaw estimate follows it between frames
    goal_bearing: bool = True  # the head estimates the goals' bearings about the track axis; yaw = bearing - heading
    scan_memory: bool = True  # scandots out of view come from a memory of the in-view estimates moved by odometry
    memory_frames: int = 20  # camera frames the memory keeps (20: 2 s at 10 Hz)
    memory_radius: float = 0.05  # memory's Gaussian kernel radius (m)
    memory_prior: float = 0.1  # weight of the network's own estimate against one stored point on the spot
    memory_decay: float = 1.0  # a stored point keeps this share of its weight at each new frame (1: all frames alike)
    # Why: a bar's views place it a row either side, so the plain mean of a cell on it mixes raised and ground views
    # and reads it low
    memory_answer_share: float = 0.0
    """with `scan_raised_class`: a cell where this share of stored views answered alike reads their mean alone (0:
    plain mean)"""
    # Why: where a bar's place is uncertain the MSE-best estimate is its mean over the places, a low bump over 2-3 rows
    # (a 0.19 m bar peaks at 0.09-0.14 m from every place in view, session 30), where the likelier answer puts the
    # whole bar on a row. It starts answering "not raised" with the plain estimate, so DAgger may add it to a
    # checkpoint saved without it
    scan_raised_class: bool = False
    """the head also answers raised or not per scandot in view; the memory stores the value under the likelier
    answer"""

    def __post_init__(self) -> None:
        if self.name not in STUDENTS:
            raise ValueError(f"student={self.name!r}; choose from {STUDENTS}")
        if self.input_coding not in ("counts", "time_bins"):
            raise ValueError(f"student.input_coding={self.input_coding!r}; choose counts or time_bins")
        if self.input_coding == "time_bins" and not (self.spiking and self.input == "events"):
            raise ValueError("student.input_coding=time_bins needs a spiking student on events")
        if self.goal_bearing and not self.heading:
            raise ValueError(
                "student.goal_bearing=true needs student.heading=true: the yaw is the bearing less the heading"
            )
        if not 0.0 < self.memory_decay <= 1.0:
            raise ValueError(f"student.memory_decay={self.memory_decay}: choose a share in (0, 1]")
        if not 0.0 <= self.memory_answer_share <= 1.0:
            raise ValueError(
                f"student.memory_answer_share={self.memory_answer_share}: choose a share in [0, 1] (0: the plain mean)"
            )
        if self.memory_answer_share > 0 and not self.scan_raised_class:
            raise ValueError(
                "student.memory_answer_share > 0 reads the memory by its answers: it needs "
                "student.scan_raised_class=true"
            )
        if (
            self.memory_frames < 1 or self.memory_radius <= 0 or self.memory_prior <= 0
        ):  # the prior fills cells never seen
            raise ValueError(
                f"student.memory_frames={self.memory_frames}, memory_radius={self.memory_radius}, memory_prior="
                f"{self.memory_prior}: choose at least one frame and a radius and prior above 0"
            )
        if self.scan_raised_class and not self.scan_memory:
            raise ValueError(
                "student.scan_raised_class=true chooses what the scan memory stores: it needs student.scan_memory=true"
            )


# the scan memory's keys: geometry, not weights, so evaluate may change them (``evaluate.student_memory``), distill may
# write others into ``model.pt`` than it trained with (``distill.model_memory``), and DAgger may go on from a checkpoint
# saved with others
MEMORY_KEYS = tuple(f.name for f in fields(StudentConfig) if f.name.startswith("memory_"))
_STUDENT_TYPES = get_type_hints(StudentConfig)
StudentMemoryConfig = make_dataclass(
    "StudentMemoryConfig",
    [
        (
            name,
            Optional[_STUDENT_TYPES[name]],
            field(default=None, metadata={"help": f"the student's `{name}` (null: the checkpoint's)"}),
        )
        for name in MEMORY_KEYS
    ],
)
StudentMemoryConfig.__doc__ = "A student's scan-memory keys, each optional; null keeps the checkpoint's."


def memory_overrides(memory) -> dict:
    """The keys a ``StudentMemoryConfig`` sets (those left None keep the checkpoint's)."""
    return {k: getattr(memory, k) for k in MEMORY_KEYS if getattr(memory, k) is not None}
