"""Typed configuration schema: one dataclass tree for every stage, registered with Hydra's ConfigStore.

YAML files in ``conf/`` fill it in; the schema makes Hydra reject unknown keys and badly typed
values at composition time, before any work starts.
"""

from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass
from importlib import resources
from pathlib import Path
from typing import List, Optional, get_type_hints

from hydra.core.config_store import ConfigStore

from esparkour.algorithms.distillation import DistillConfig
from esparkour.envs.parkour_env import EnvConfig
from esparkour.policies.student import MEMORY_KEYS, StudentConfig
from esparkour.snn.neurons import NeuronConfig
from esparkour.recording.recorder import RecordConfig
from esparkour.sensors.lighting import LightingConfig
from esparkour.sensors.suite import SensorConfig
from esparkour.world.physics import SimConfig
from esparkour.world.robot import RobotConfig
from esparkour.world.terrain import TerrainConfig


@dataclass
class PPOConfig:
    """rsl-rl PPO keyword arguments; DESIGN section 4 defaults."""

    learning_rate: float = 2.0e-4
    schedule: str = "adaptive"
    desired_kl: float = 0.01
    clip_param: float = 0.2
    entropy_coef: float = 0.01
    num_learning_epochs: int = 5
    num_mini_batches: int = 4
    gamma: float = 0.99
    lam: float = 0.95
    value_loss_coef: float = 1.0
    max_grad_norm: float = 1.0
    use_clipped_value_loss: bool = True


@dataclass
class TeacherConfig:
    """The privileged ANN teacher and how train-teacher trains it."""

    iterations: int = 3000
    num_steps_per_env: int = 24
    save_interval: int = 20
    actor_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])
    critic_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])
    activation: str = "elu"
    init_noise_std: float = 0.5  # 1.0 (Extreme Parkour) drowns every reward in the action-rate penalty at our batch size
    # a ceiling on the action noise's std (rsl-rl's std_range); a resumed policy's larger std is lowered to it.
    # Why: with entropy_coef 0.01 the std grew from 0.5 to 1.27 by iteration 6860, and the noisy training
    # policy cleared 30-40 % of the gap tracks at level 2.5 that its deterministic self cleared at level 3 every
    # time, so the curriculum kept it off the wide gaps
    max_noise_std: Optional[float] = None
    obs_normalization: bool = True
    ppo: PPOConfig = field(default_factory=PPOConfig)


# a student's ``memory_*`` keys (``policies.student.StudentConfig``), each optional: None keeps the checkpoint's
_STUDENT_TYPES = get_type_hints(StudentConfig)
StudentMemoryConfig = make_dataclass("StudentMemoryConfig", [
    (name, Optional[_STUDENT_TYPES[name]], None) for name in MEMORY_KEYS])


@dataclass
class EvaluateConfig:
    policy: str = "teacher"
    level: int = 3
    episodes: int = 32  # per terrain type
    speed: float = 1.0  # commanded m/s
    terrain_seed: int = 1000  # a terrain not used in training
    # tracks per terrain type, each driven by episodes / layouts robots: one layout is one draw of gap widths and
    # spacings, and on one track per type the teacher's level-3 gap success was 100 % on terrain 1000, 72 % on 2000
    layouts: int = 4
    # the student's scan-memory keys for this evaluation, where set: the memory is geometry, not learned, so it can
    # change without retraining (e.g. evaluate.student_memory.memory_decay=0.8)
    student_memory: StudentMemoryConfig = field(default_factory=StudentMemoryConfig)
    student_oracle: str = "none"  # diagnostic: yaw | yaw_scandots give a student the privileged yaw (and scandots); yaw_view_scandots the yaw and a scan memory fed the true scandots in view; track_axis the yaw down the track
    # diagnostic: teacher has the teacher's actor (``teacher=``, default the shipped one) act on the student's estimates
    student_actor: str = "student"


CONDITIONS = ["normal", "overexposed", "underexposed", "high_speed"]


@dataclass
class PipelineConfig:
    students: List[str] = field(default_factory=lambda: ["event_snn", "event_ann", "depth_ann"])
    lightings: List[str] = field(default_factory=lambda: list(CONDITIONS))
    robustness: List[str] = field(default_factory=lambda: ["event_snn", "depth_ann"])  # evaluated under every lighting
    stage_overrides: List[str] = field(default_factory=list)  # passed to every stage, e.g. ["evaluate.episodes=8"]


@dataclass
class ExperimentConfig:
    """Root of every stage's config: the world, the models and what the stage should do."""

    stage: str = "???"
    profile: str = "full"
    seed: int = 0
    num_envs: int = 512
    timestep: int = 4  # SNN time steps T
    threads: int = 2  # CPU threads of torch and of the sensors' numba loops: 1 per job when two jobs share 2 cores
    checkpoint: Optional[str] = None
    resume: bool = False
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
    teacher: Optional[str] = None  # distill: the teacher checkpoint (default models/teacher/model.pt)
    teacher_training: TeacherConfig = field(default_factory=TeacherConfig)
    student: StudentConfig = field(default_factory=StudentConfig)
    neuron: NeuronConfig = field(default_factory=NeuronConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    pipeline: PipelineConfig = field(default_factory=PipelineConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)


def config_dir() -> Path:
    """Directory of the shipped YAML configs (``conf/`` in the repository, ``esparkour/conf`` when installed)."""
    return Path(str(resources.files("esparkour.conf")))


def register_schema() -> None:
    ConfigStore.instance().store(name="experiment_schema", node=ExperimentConfig)


def compose_stage(stage: str, overrides: list[str]):
    """A stage's config with ``overrides``, outside ``esparkour``'s CLI (the diagnostics under ``reports``)."""
    from hydra import compose, initialize_config_dir

    register_schema()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        return compose(stage, overrides=overrides)
