"""How the teacher and the students are trained (``teacher_training``, ``distill``): plain dataclasses that import
nothing heavy.

Why apart from the algorithms: the command line reads every stage's keys, and refuses a bad value, before it loads
torch, so it answers at once. Each field's trailing comment (or the string below it) is its meaning, shown by
``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

from esparkour.policies.config import StudentConfig, StudentMemoryConfig

RAISED_HEIGHT = (
    0.08  # m: above level-3 roughness (at most 0.035 m) and the base's bob, below the lowest hurdle and step
)


@dataclass
class PPOConfig:
    """rsl-rl PPO keyword arguments; DESIGN section 4 defaults."""

    learning_rate: float = 2.0e-4  # PPO learning rate
    schedule: str = "adaptive"  # learning-rate schedule (`adaptive`: by KL)
    desired_kl: float = 0.01  # target KL of the adaptive schedule
    clip_param: float = 0.2  # PPO clip range
    entropy_coef: float = 0.01  # entropy bonus
    num_learning_epochs: int = 5  # passes over each rollout
    num_mini_batches: int = 4  # mini-batches per pass
    gamma: float = 0.99  # discount
    lam: float = 0.95  # GAE lambda
    value_loss_coef: float = 1.0  # weight of the value loss
    max_grad_norm: float = 1.0  # gradient norm clip
    use_clipped_value_loss: bool = True  # clip the value loss as the policy loss


@dataclass
class TeacherConfig:
    """How `train-teacher` trains the PPO teacher (``algorithms/teacher.py``)."""

    iterations: int = 3000  # PPO iterations to train to (a resume counts from the checkpoint's iteration)
    num_steps_per_env: int = 24  # steps per robot per iteration
    save_interval: int = 20  # iterations between checkpoints `model_N.pt`
    actor_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])  # actor MLP layer sizes
    critic_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])  # critic MLP layer sizes
    activation: str = "elu"  # activation of both MLPs
    # 1.0 (Extreme Parkour) drowns every reward in the action-rate penalty at our batch size
    init_noise_std: float = 0.5
    """initial action noise std (Extreme Parkour's 1.0 buries every reward under the action-rate penalty here)"""
    # rsl-rl's std_range. Why: with entropy_coef 0.01 the std grew from 0.5 to 1.27 by iteration 6860, and the noisy
    # training policy cleared 30-40 % of the gap tracks at level 2.5 that its deterministic self cleared at level 3
    # every time, so the curriculum kept it off the wide gaps
    max_noise_std: Optional[float] = None
    """ceiling on the action noise std; a resumed larger std starts at it (empty: none)"""
    obs_normalization: bool = True  # normalise observations by running mean and std
    ppo: PPOConfig = field(default_factory=PPOConfig)

    def __post_init__(self) -> None:
        if self.max_noise_std is not None and self.max_noise_std <= 0:
            raise ValueError(
                f"teacher_training.max_noise_std={self.max_noise_std}: a ceiling on the action noise must be positive "
                "(or null: none)"
            )


def check_raised_weight(weight: float, height: float) -> None:
    """Refuse a weight or height that would make the raised-ground loss meaningless (``ValueError`` naming the keys)."""
    if weight <= 0 or height <= 0:
        raise ValueError(
            f"distill.scan_raised_weight={weight}, scan_raised_height={height}: choose a weight above 0 "
            "(1: every scandot alike) and a height above 0 m"
        )


@dataclass
class DistillConfig:
    """How `distill` trains a student (``algorithms/distillation.py``): phase A, phase 0, warm-up and DAgger."""

    warmup_iterations: int = 100  # iterations in which the teacher acts before DAgger
    dagger_iterations: int = 900  # DAgger iterations after warm-up
    mixing_iterations: int = 300  # DAgger iterations over which the teacher's share falls from 1 to 0
    num_steps_per_env: int = 24  # truncated BPTT window (policy steps)
    learning_rate: float = 1.0e-3  # learning rate (a resume uses this, not the checkpoint's)
    max_grad_norm: float = 1.0  # gradient norm clip
    actor_updates: int = 8  # actor-only steps per iteration on buffered steps (0: off)
    actor_buffer: int = 100  # iterations of buffered steps the actor-only steps draw from
    actor_own_inputs: bool = True  # actor-only steps also fit the labels from the student's own estimates
    actor_teacher_inputs: bool = True
    """actor-only steps fit the labels from the teacher's observation (false: own estimates alone)"""
    vision_updates: int = 2  # encoder + GRU steps per iteration on replayed camera frames (0: off)
    vision_batch: int = 64  # frames per vision step
    vision_buffer: int = 30  # iterations of camera frames the vision replay draws from
    end_to_end: bool = False  # the action loss also trains encoder and GRU (the paper's; needed for a free latent)
    scan_raised_weight: float = 1.0
    """> 1: within each frame, weigh scandots on raised ground this much against 1 (1: off)"""
    scan_raised_height: float = RAISED_HEIGHT  # a scandot this high (m) or more above the nominal ground is raised
    # Why small: the cross-entropy of a frame is some 0.1-0.3, its scan MSE 0.005-0.04, and the GRU and encoder it
    # shares must keep both
    raised_class_weight: float = 0.02  # weight of the answers' cross-entropy against the squared error of their values
    save_interval: int = 20  # iterations between checkpoints
    # On three 500-iteration runs the 6 of the last fifth (iterations 400-499) cleared 281, 256 and 228 points of
    # level 3 (the five terrains' success %, summed) where the final checkpoints cleared 203, 181 and 159
    average_fraction: float = 0.0
    """`model.pt` is the mean of the checkpoints of this last fraction of iterations (0: the last)"""
    # Why: the memory is geometry, not weights, so the validation terrain may pick its keys after DAgger; written into
    # model.pt, `evaluate` reads them with no flags
    model_memory: StudentMemoryConfig = field(default_factory=StudentMemoryConfig)
    """the scan-memory keys `model.pt` carries (null: those DAgger trained with, `student.memory_*`)"""
    # A checkpoint saved during phase 0 continues it to this many frames; raised on a finished one (a
    # pretrained.pt), it extends the fit on new frames
    pretrain_frames: int = 0  # phase 0: camera frames the teacher drives for the encoder's fit (0: no phase 0)
    pretrain_reuse: float = 2.0
    """phase 0: draws of each fresh frame, on average, while the ring holds it (1: each frame seen once)"""
    pretrain_ring: int = 131072  # phase 0: frames the ring holds (5 kB each as time-bin bits: 661 MB)
    pretrain_holdout: int = 16384  # phase 0: held-out frames, driven on a terrain of their own, for the fit's curve
    pretrain_holdout_seed: int = 3000  # phase 0: the held-out terrain's seed (no training or test terrain uses it)
    pretrain_report_every: int = 50000  # phase 0: fresh frames between held-out fits (`pretrain.csv`)
    pretrain_milestones: List[int] = field(
        default_factory=list
    )  # phase 0: frame counts kept as `pretrained_<frames>.pt`
    pretrain_save_minutes: float = 5.0  # phase 0: minutes between checkpoints (`latest.pt`): the most a kill may lose
    pretrain_learning_rate: float = 3.0e-3  # phase 0: learning rate
    pretrain_firing_rate: float = 0.1  # phase 0: scale a spiking encoder to fire at this rate first (0: not)
    pretrain_mirror: bool = False  # phase 0: flip half of each batch left to right, scandots swapped to match
    pretrain_depth_weight: float = 0.0
    """phase 0: weight of the camera's true depth, predicted from the encoder's last map, against the scandots (0:
    off; ``algorithms.depth_target``)"""
    actor_pretrain_iterations: int = 0
    """phase A: iterations of actor-only DAgger on robots without a camera (0: no phase A)"""
    actor_pretrain_envs: int = 256  # phase A: robots
    actor_pretrain_mixing: int = 40  # phase A: iterations over which the teacher's share falls from 1 to 0
    actor_pretrain_updates: int = 8  # phase A: actor steps per iteration
    actor_pretrain_batch: int = 2048  # phase A: samples per actor step
    actor_pretrain_buffer: int = 40  # phase A: iterations of samples the steps draw from

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(
                f"distill.warmup_iterations={self.warmup_iterations} + distill.dagger_iterations="
                f"{self.dagger_iterations}: choose at least one iteration in all"
            )
        check_raised_weight(self.scan_raised_weight, self.scan_raised_height)
        if self.raised_class_weight < 0:
            raise ValueError(f"distill.raised_class_weight={self.raised_class_weight}: choose 0 or more")
        if self.actor_updates > 0 and not (self.actor_teacher_inputs or self.actor_own_inputs):
            raise ValueError(
                "distill.actor_updates > 0 needs distill.actor_teacher_inputs or distill.actor_own_inputs true: "
                "the actor's steps fit the labels from one of them"
            )
        if not 0.0 <= self.average_fraction < 1.0:
            raise ValueError(
                f"distill.average_fraction={self.average_fraction}: choose 0 (the last checkpoint alone) up to, not "
                "including, 1 (every checkpoint of the run)"
            )
        phase_a = {k: getattr(self, f"actor_pretrain_{k}") for k in ("envs", "mixing", "updates", "batch", "buffer")}
        if self.actor_pretrain_iterations < 0 or (self.actor_pretrain_iterations > 0 and min(phase_a.values()) < 1):
            raise ValueError(
                f"distill.actor_pretrain_iterations={self.actor_pretrain_iterations}: choose 0 (off), or more with "
                + ", ".join(f"distill.actor_pretrain_{k}={v}" for k, v in phase_a.items())
                + " each >= 1"
            )
        if self.pretrain_frames < 0:
            raise ValueError(
                f"distill.pretrain_frames={self.pretrain_frames}: choose 0 (off) or the fresh frames phase 0 makes"
            )
        if self.pretrain_frames > 0:
            self._check_phase_0()

    def _check_phase_0(self) -> None:
        checks = {
            "pretrain_frames": self.pretrain_frames >= self.vision_batch,
            "pretrain_reuse": self.pretrain_reuse > 0,
            "pretrain_ring": self.pretrain_ring >= self.vision_batch,
            "pretrain_report_every": self.pretrain_report_every >= 1,
            "pretrain_save_minutes": self.pretrain_save_minutes > 0,
            "pretrain_depth_weight": self.pretrain_depth_weight >= 0,
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise ValueError(
                f"distill.{bad[0]}: the streamed phase 0 needs pretrain_frames and pretrain_ring at least "
                f"distill.vision_batch={self.vision_batch}, pretrain_reuse > 0, pretrain_report_every >= 1, "
                f"pretrain_save_minutes > 0 and pretrain_depth_weight >= 0 (got frames {self.pretrain_frames}, reuse "
                f"{self.pretrain_reuse}, ring {self.pretrain_ring}, report every {self.pretrain_report_every}, save "
                f"every {self.pretrain_save_minutes} min, depth weight {self.pretrain_depth_weight})"
            )

    @property
    def iterations(self) -> int:
        return self.warmup_iterations + self.dagger_iterations


def check_distillable(distill: DistillConfig, student: StudentConfig) -> None:
    """Refuse a student that ``distill`` cannot teach (``ValueError`` naming the keys): what the two configs need of
    each other, as the CLI checks before any work and DAgger when it is built."""
    if not distill.end_to_end and student.scan_weight <= 0:
        raise ValueError(
            "distill.end_to_end=false needs student.scan_weight > 0: a free latent learns only through the action loss"
        )
    if student.scan_raised_class and student.scan_weight <= 0:
        raise ValueError(
            f"student.scan_raised_class=true learns from the scandots: it needs student.scan_weight > 0 "
            f"(is {student.scan_weight})"
        )
