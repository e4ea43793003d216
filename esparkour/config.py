"""Typed configuration schema: one dataclass tree for every stage, registered with Hydra's ConfigStore.

YAML files in ``conf/`` fill it in; the schema makes Hydra reject unknown keys and badly typed values at composition
time, and each dataclass refuses values that cannot be right (``__post_init__``), before any work starts. Every
dataclass of the tree lives in a light ``config`` module beside its concept (``world/config.py``, ``envs/config.py``
...), which imports nothing heavy: the command line reads and checks a config without loading torch, MuJoCo or numba.
This module holds the root, the keys of ``evaluate`` and ``pipeline``, and the ways to compose a stage's config.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import List, Optional

from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig

from esparkour.algorithms.config import DistillConfig, TeacherConfig
from esparkour.envs.config import EnvConfig
from esparkour.policies.config import ORACLES, StudentConfig, StudentMemoryConfig, memory_overrides
from esparkour.recording.config import RecordConfig
from esparkour.sensors.config import LightingConfig, SensorConfig
from esparkour.snn.config import NeuronConfig
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

POLICIES = ("teacher", "student")
STUDENT_ACTORS = ("student", "teacher")


@dataclass
class EvaluateConfig:
    """How `evaluate` runs its episodes (``stages/evaluate.py``). See docs/evaluation.md."""

    policy: str = "teacher"  # `teacher` or `student`
    level: int = 3  # terrain level of every episode (same obstacles in every profile)
    episodes: int = 32  # episodes per terrain type (a multiple of `layouts`)
    speed: float = 1.0  # commanded speed (m/s)
    terrain_seed: int = 1000  # terrain seed, never trained on (1000; 2000, 3000, 4000 for checks)
    # one layout is one draw of gap widths and spacings, and on one track per type the teacher's level-3 gap success
    # was 100 % on terrain 1000, 72 % on 2000
    layouts: int = 4  # tracks per terrain type, each its own draw of obstacle sizes and spacings
    # the memory is geometry, not learned, so it can change without retraining (e.g.
    # evaluate.student_memory.memory_decay=0.8)
    student_memory: StudentMemoryConfig = field(default_factory=StudentMemoryConfig)
    student_oracle: str = "none"
    """diagnostic: `none`, `yaw`, `yaw_scandots`, `yaw_view_scandots`, `track_axis` (privileged inputs in place of
    estimates)"""
    student_actor: str = "student"  # `student`, or `teacher`: the teacher's actor acts on the student's estimates

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"evaluate.policy={self.policy!r}; choose teacher or student")
        if self.layouts < 1 or self.episodes < 1:
            raise ValueError(f"evaluate.episodes={self.episodes}, evaluate.layouts={self.layouts}: choose both >= 1")
        if self.episodes % self.tracks:
            raise ValueError(
                f"evaluate.episodes={self.episodes} does not split evenly over evaluate.layouts={self.layouts} tracks "
                f"per terrain type: choose episodes that are a multiple of layouts"
            )
        if self.student_oracle not in ORACLES:
            raise ValueError(f"evaluate.student_oracle={self.student_oracle!r}; choose from {ORACLES}")
        if self.student_actor not in STUDENT_ACTORS:
            raise ValueError(f"evaluate.student_actor={self.student_actor!r}; choose student or teacher")
        if self.student_actor == "teacher" and self.policy != "student":
            raise ValueError(
                "evaluate.student_actor=teacher hands the teacher a student's estimates: it needs "
                "evaluate.policy=student"
            )
        memory = self.memory_overrides()
        if memory and self.policy != "student":
            raise ValueError(
                f"evaluate.student_memory sets {', '.join(memory)}, but evaluate.policy={self.policy} has no scan "
                "memory"
            )

    @property
    def tracks(self) -> int:
        """How many tracks of each terrain type evaluation spreads its episodes over: ``layouts``, or one per episode
        where there are fewer episodes; each track gets the same number of robots."""
        return min(self.layouts, self.episodes)

    def memory_overrides(self) -> dict:
        """The scan-memory keys ``student_memory`` sets (those left None keep the checkpoint's)."""
        return memory_overrides(self.student_memory)


CONDITIONS = ["normal", "overexposed", "underexposed", "high_speed"]
TRAINING = ("none", "quick", "full")  # `pipeline.train`: the shipped models, or trained at that profile's size


@dataclass
class PipelineConfig:
    """What `esparkour pipeline` runs (``stages/pipeline.py``)."""

    train: str = "none"
    """`none`: measure the shipped models (`models/teacher/model.pt`, `models/student/NAME/model.pt`); `quick`: distil
    the students at the quick profile's size first (a smoke test in minutes); `full`: at the full profile's (the real
    recipe, hours)"""
    students: List[str] = field(
        default_factory=lambda: ["event_snn", "event_ann", "depth_ann"]
    )  # students to measure (`train=none`) or to distil
    lightings: List[str] = field(
        default_factory=lambda: list(CONDITIONS)
    )  # lighting conditions of the robustness table
    robustness: List[str] = field(
        default_factory=lambda: ["event_snn", "event_ann", "depth_ann"]
    )  # students evaluated under every lighting
    # 16 a type fit the default job in 15 minutes on 2 cores (README, "The main job"); 32 are `evaluate`'s
    episodes: int = 16  # episodes per terrain type of every evaluation (a multiple of `evaluate.layouts`)
    jobs: int = 2  # evaluations run side by side, each with `threads` / `jobs` threads
    stage_overrides: List[str] = field(default_factory=list)
    """overrides passed to every child stage after the pipeline's own, e.g. `[evaluate.layouts=2]`"""

    def __post_init__(self) -> None:
        if self.train not in TRAINING:
            raise ValueError(
                f"pipeline.train={self.train!r}; choose none (the shipped models), quick (minutes) or full (hours)"
            )
        if self.episodes < 1 or self.jobs < 1:
            raise ValueError(f"pipeline.episodes={self.episodes}, pipeline.jobs={self.jobs}: choose both >= 1")


@dataclass
class ExperimentConfig:
    """Keys at the root of the tree."""

    stage: str = "???"  # which stage runs; each `conf/STAGE.yaml` sets it (do not set it by hand)
    profile: str = "full"
    """run size: `full` (long CPU runs) or `quick` (minutes on 2 cores); the pipeline's children take theirs from
    `pipeline.train`"""
    seed: int = 0  # random seed of the run (terrain layout, robots, networks)
    num_envs: int = 512  # number of robots stepped in parallel
    timestep: int = 4
    """the SNN's number of time steps T, and the number of event time bins a `time_bins` student sees (ANN students
    run with T = 1)"""
    threads: int = 2  # CPU threads of torch and of the sensors' numba loops; give each of two side-by-side jobs 1
    checkpoint: Optional[str] = None  # checkpoint to continue (training stages) or to run (`evaluate`, `energy-report`)
    resume: bool = False  # continue the newest run of this stage (`runs/STAGE/**/latest.pt`)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
    teacher: Optional[str] = None
    """teacher checkpoint that `distill` and `pipeline` learn from and `evaluate.student_actor=teacher` acts with
    (empty: `models/teacher/model.pt`)"""
    teacher_training: TeacherConfig = field(default_factory=TeacherConfig)
    student: StudentConfig = field(default_factory=StudentConfig)
    neuron: NeuronConfig = field(default_factory=NeuronConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    pipeline: PipelineConfig = field(default_factory=PipelineConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)

    def __post_init__(self) -> None:
        if self.threads < 1:
            raise ValueError(f"threads={self.threads}; it must be at least 1")


def config_dir() -> Path:
    """Directory of the shipped YAML configs (``conf/`` in the repository, ``esparkour/conf`` when installed)."""
    return Path(str(resources.files("esparkour.conf")))


def register_schema() -> None:
    ConfigStore.instance().store(name="experiment_schema", node=ExperimentConfig)


def compose_stage(stage: str, overrides: list[str]) -> DictConfig:
    """A stage's config with ``overrides``, outside ``esparkour``'s CLI (the diagnostics, the help, the docs)."""
    register_schema()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        return compose(stage, overrides=overrides)
