"""The env's config keys (``env``): plain dataclasses that import nothing heavy.

Why apart from the modules that use them: the command line reads every stage's keys before it loads MuJoCo, torch or
numba, so it answers at once. Each field's trailing comment (or the string below it) is its meaning, shown by
``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import List, Optional


@dataclass
class CommandConfig:
    """Speed commands and goals (``envs/goals.py``). DESIGN section 4: cmd vx ~ U[0, 1.5], zeroed below 0.2; goal
    reached within 0.2 m."""

    speed_range: List[float] = field(
        default_factory=lambda: [0.0, 1.5]
    )  # range of commanded speeds (m/s) drawn per episode
    zero_below: float = 0.2  # a drawn speed below this is set to 0 (a standing command)
    fixed_speed: Optional[float] = None  # one speed for every robot (evaluation sets it from `evaluate.speed`)
    goal_radius: float = 0.2  # a goal counts as reached within this distance (m)
    # Without this a robot that misses a goal by more than goal_radius must turn back to it, and a vision student,
    # which cannot see goals, never recovers: the yaw label points behind it.
    pass_goal_line: bool = True  # a goal also counts once the robot is past it along the track


@dataclass
class RewardConfig:
    """Reward scales of Extreme Parkour (``envs/rewards.py``, DESIGN section 4), each per second."""

    tracking_goal_vel: float = 1.5  # reward scale: velocity towards the current goal
    tracking_yaw: float = 0.5  # reward scale: heading towards the current goal
    lin_vel_z: float = -1.0  # penalty scale: vertical base velocity
    ang_vel_xy: float = -0.05  # penalty scale: roll and pitch rates
    orientation: float = -1.0  # penalty scale: base tilt
    dof_acc: float = -2.5e-7  # penalty scale: joint accelerations
    # Extreme Parkour: -10; see CHANGELOG: at -10 our CPU-sized teacher learned to stop before obstacles
    collision: float = -1.0  # penalty scale: contacts of penalised bodies, per second and body (Extreme Parkour: -10)
    action_rate: float = -0.1  # penalty scale: change of action between steps
    delta_torques: float = -1.0e-7  # penalty scale: change of torques between steps
    torques: float = -1.0e-5  # penalty scale: squared torques
    hip_pos: float = -0.5  # penalty scale: hip angles away from default
    dof_error: float = -0.04  # penalty scale: joint angles away from default
    feet_stumble: float = -1.0  # penalty scale: feet hitting vertical faces
    feet_edge: float = -1.0  # penalty scale: feet on obstacle edges
    only_positive: bool = True  # clip each step's total reward at zero

    def scales(self) -> dict[str, float]:
        return {k: v for k, v in asdict(self).items() if k != "only_positive" and v != 0.0}


@dataclass
class CurriculumConfig:
    """The terrain curriculum (``envs/curriculum.py``). DESIGN section 3: start at U{0..5}; promote past 0.8, demote
    below 0.4 of the expected distance."""

    enabled: bool = True  # terrain curriculum: promote and demote robots by distance covered (false: frozen levels)
    max_init_level: int = 5  # highest starting level (and highest `resample` level)
    # a fine-tune can spend its robots on the hard levels
    min_init_level: int = 0  # lowest starting level (and lowest `resample` level)
    promote_fraction: float = 0.8  # promote a robot that covers more than this share of the expected distance
    demote_fraction: float = 0.4  # demote a robot that covers less than this share of the expected distance
    fixed_level: int = -1  # >= 0 pins every robot to that level (evaluation); disables the curriculum
    # rehearsal, so a policy that climbed past a level keeps solving it (the teacher at 4940 cleared 66 % of level-6
    # hurdles and 6 % of level-3 ones, whose robots had all moved on)
    rehearsal_fraction: float = 0.0  # share of episode ends that send the robot to a random level at or below its own
    # so that a few robots see many tracks. Distillation's 32 robots otherwise drove the same 32 tracks all run long,
    # and an event encoder fitted their frames to R^2 0.72 but the later frames of those same robots only to 0.41
    # (``diagnostics.encoder_fit``)
    resample: bool = False
    """with the curriculum off: every episode end draws a new level and a new track of the robot's type"""

    def __post_init__(self) -> None:
        if not 0.0 <= self.rehearsal_fraction <= 1.0:
            raise ValueError(f"env.curriculum.rehearsal_fraction={self.rehearsal_fraction}: choose a share in [0, 1]")


@dataclass
class RandomizationConfig:
    """Domain randomisation (``envs/randomization.py``): Extreme Parkour's ranges; DESIGN section 2 gives the
    friction range."""

    friction: List[float] = field(default_factory=lambda: [0.4, 1.25])  # range of ground friction drawn per robot
    added_mass: List[float] = field(default_factory=lambda: [0.0, 3.0])  # range of mass added to the trunk (kg)
    motor_strength: List[float] = field(default_factory=lambda: [0.8, 1.2])  # range of the per-joint PD gain factor
    push_interval_s: float = 8.0  # seconds between random pushes (0: no pushes)
    push_velocity: float = 0.5  # largest |dv| a push adds to the base's xy velocity (m/s)
    action_delay: bool = False  # apply the previous policy step's action (20 ms latency)


@dataclass
class ObservationConfig:
    """Observation terms (``envs/observations.py``): proprioception, scandots, the critic's privileged state."""

    ang_vel_scale: float = 0.25  # scale of the angular velocity observation
    dof_vel_scale: float = 0.05  # scale of the joint velocity observation
    lin_vel_scale: float = 2.0  # scale of the linear velocity observation (critic)
    scandot_x: List[float] = field(default_factory=lambda: [-0.45, 1.2, 12])
    """scandot grid along the heading: start, stop (m), count"""
    scandot_y: List[float] = field(
        default_factory=lambda: [-0.75, 0.75, 11]
    )  # scandot grid across: start, stop (m), count
    scandot_offset: float = 0.3  # scandot value = clip(z_base - offset - h, -1, ceiling) (m)
    # an experiment on how far a policy relies on pit depths, which the camera never sees
    scandot_ceiling: float = 1.0  # deepest scandot reading for every policy, the teacher included (m)
    clip: float = 100.0  # clip on every observation value


@dataclass
class TerminationConfig:
    """Episode ends (``envs/parkour_env.py``)."""

    max_roll_pitch: float = 1.5  # end the episode above this |roll| or |pitch| (rad)
    min_base_height: float = -0.25  # end the episode with the base this far below the track surface (m)
    trunk_contact: bool = True  # end the episode when the trunk touches the ground or an obstacle
    # A stop is a failure, like a fall. Without it our teacher learned to stand before obstacles, where facing the
    # goal keeps paying the yaw reward.
    stall_s: float = 4.0
    """training: stop a robot that covers less than `stall_distance` in this many seconds (0: off; evaluate sets 0)"""
    stall_distance: float = 0.3  # distance (m) a robot must cover in `stall_s` seconds


@dataclass
class OdometryConfig:
    """The students' odometry (``envs/odometry.py``): the true velocity with a scale error and noise."""

    scale_noise: float = 0.05  # sigma of the per-episode relative scale error of the `odometry` group's velocity
    noise: float = 0.05  # sigma of the white noise on each odometry reading (m/s)


@dataclass
class ScanNoiseConfig:
    """The teacher actor's scandots degraded as a student estimates them (``envs/scan_noise.py``)."""

    episode_fraction: float = 0.0  # share of episodes whose actor scandots are degraded (0: off)
    shift_m: List[float] = field(default_factory=lambda: [-0.1, 0.1])
    """range of the grid's shift along the heading (m, + reads ahead)"""
    blur_cells: List[float] = field(default_factory=lambda: [0.0, 1.0])
    """range of the Gaussian blur along the rows (rows)"""
    gain: List[float] = field(
        default_factory=lambda: [0.5, 1.0]
    )  # range of the gain on each frame's deviations from its median
    std: float = 0.03  # white noise on every scandot every step (m)
    model: str = ""  # a fitted scan error model (.npz) whose errors replace the four keys above

    def __post_init__(self) -> None:
        """Refuse ranges the draws cannot use, naming the key."""
        if not 0.0 <= self.episode_fraction <= 1.0:
            raise ValueError(f"env.scan_noise.episode_fraction={self.episode_fraction}: a share of episodes, 0 to 1")
        for name in ("shift_m", "blur_cells", "gain"):
            lo_hi = list(getattr(self, name))
            if len(lo_hi) != 2 or lo_hi[0] > lo_hi[1]:
                raise ValueError(f"env.scan_noise.{name}={lo_hi}: give [low, high] with low <= high")
        if self.blur_cells[0] < 0 or self.gain[0] < 0 or self.std < 0:
            raise ValueError("env.scan_noise: blur_cells, gain and std cannot be negative")

    @property
    def enabled(self) -> bool:
        return self.episode_fraction > 0


STUDENT_REFUSAL = (
    "env.scan_noise degrades the teacher actor's scandots, which a student learns and is scored on as the truth: set "
    "env.scan_noise.episode_fraction=0 for students (it is for train-teacher and a teacher's evaluation)"
)


@dataclass
class EnvConfig:
    """The batched environment (``envs/``): commands, rewards, curriculum, randomisation, observations, episode ends,
    odometry and the scandot degradation."""

    commands: CommandConfig = field(default_factory=CommandConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    observations: ObservationConfig = field(default_factory=ObservationConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    scan_noise: ScanNoiseConfig = field(default_factory=ScanNoiseConfig)
    spawn_xy_noise: float = 0.2  # random offset of the spawn point (m)
    spawn_yaw_noise: float = 0.3  # random offset of the spawn heading (rad)
