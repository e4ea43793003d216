"""The world's config keys (``sim``, ``robot``, ``terrain``): plain dataclasses that import nothing heavy.

Why apart from the modules that use them: the command line reads every stage's keys (its help, its refusals of bad
values) before it loads MuJoCo or numba, so it answers at once. Each field's trailing comment (or the string below
it) is its meaning, shown by ``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List

TERRAIN_TYPES = ("gap", "step", "hurdle", "parkour", "flat")
DIFFICULTY_LEVELS = 10  # Extreme Parkour's grid: level r has difficulty d = r / 9


@dataclass
class SimConfig:
    """Physics stepping (``world/physics.py``), set by the ``sim`` group. DESIGN section 2: 5 ms physics, decimation 4
    (a 50 Hz policy), 20 s episodes."""

    dt: float = 0.005  # physics time step (s)
    decimation: int = 4  # physics steps per policy step (4: a 50 Hz policy)
    episode_length_s: float = 20.0  # episode length before a time-out (s)
    nthread: int = 0  # threads of `mujoco.batch` (0: all cores)
    unstable_velocity: float = 500.0  # |qvel| above this counts as a physics blow-up; the robot is reset
    exact_motor_energy: bool = False
    """record torques and velocities of every substep for exact motor energy (`evaluate` turns it on)"""

    @property
    def policy_dt(self) -> float:
        return self.dt * self.decimation


@dataclass
class RobotConfig:
    """The robot (``world/robot.py``), set by the ``robot`` group. Go1 figures from DESIGN section 2; gains and limits
    are written into the model at load time."""

    name: str = "go1"  # robot name
    mjcf: str = "go1.xml"  # MJCF file in `esparkour/world/assets`, or an absolute path
    kp: float = 40.0  # PD position gain (N m / rad)
    kd: float = 1.0  # PD damping gain (N m s / rad)
    action_scale: float = 0.25  # joint target offset per unit of action (rad)
    action_clip: float = 4.8  # bound on |action|, in units of `action_scale`
    torque_limits: List[float] = field(
        default_factory=lambda: [23.7, 23.7, 35.55]
    )  # torque limits of hip, thigh, calf (N m)
    velocity_limits: List[float] = field(default_factory=lambda: [30.1, 30.1, 20.06])
    """joint velocity limits of hip, thigh, calf (rad/s)"""
    default_hip: List[float] = field(
        default_factory=lambda: [-0.1, 0.1, -0.1, 0.1]
    )  # default hip angles FR, FL, RR, RL (rad)
    default_thigh: List[float] = field(default_factory=lambda: [0.8, 0.8, 1.0, 1.0])
    """default thigh angles FR, FL, RR, RL (rad)"""
    default_calf: List[float] = field(default_factory=lambda: [-1.5, -1.5, -1.5, -1.5])
    """default calf angles FR, FL, RR, RL (rad)"""
    spawn_height: float = 0.32  # base height at spawn (m)
    foot_friction: float = 1.0  # foot geom friction (before randomisation)
    penalised_contact_bodies: List[str] = field(default_factory=lambda: ["trunk", "thigh", "calf", "hip"])
    """bodies whose contacts the collision penalty counts"""


def _pair(a: float, b: float) -> List[float]:
    return field(default_factory=lambda: [a, b])


@dataclass
class TerrainConfig:
    """The terrain grid (``world/terrain.py``). A `[a, b]` pair is the value at the easiest (d = 0) and hardest (d = 1)
    level, linearly interpolated; a `*_lo` / `*_hi` pair bounds a uniform draw. The `terrain` group sets `types` and
    `columns_per_type`."""

    types: List[str] = field(default_factory=lambda: list(TERRAIN_TYPES))
    """terrain types that form the grid's columns (gap, step, hurdle, parkour, flat)"""
    columns_per_type: int = 1  # tracks of each type per level (each its own draw of obstacle sizes)
    num_levels: int = 10  # rows 0 .. num_levels-1 of the 10-level difficulty scale (d = level / 9 at every size)
    length: float = 18.0  # track length (m)
    width: float = 4.0  # track width (m)
    start_platform: float = 2.5  # flat start of each track (m)
    num_goals: int = 8  # goals per track
    seed: int = 0  # terrain layout seed (`evaluate` uses `evaluate.terrain_seed` instead)
    resolution: float = 0.05  # height-map cell size (m) for scandots and goals
    border: float = 3.0  # flat ground around the grid (m), so a robot that strays does not fall off the world
    # Roughness: walking surfaces are tiled and each tile raised by U[-a, a], a = lerp(roughness, d).
    # Off by default: Extreme Parkour's [0.02, 0.06] needs ~12k tile boxes, which cut physics
    # throughput 4.5x on 2 cores (measured: 13.8k -> 3.0k policy steps/s at 256 envs).
    roughness: List[float] = _pair(0.0, 0.0)
    """tile height amplitude [easiest, hardest] (m); off by default, [0.02, 0.06] costs 4.5x physics throughput"""
    roughness_tile: float = 0.5  # roughness tile size (m)
    pit_depth: List[float] = _pair(0.2, 1.0)
    """uniform range of pit depths under gaps and stones (m), the same at every level"""
    gap_width: List[float] = _pair(0.1, 0.8)  # gap width [easiest, hardest] (m)
    gap_platform: List[float] = _pair(0.8, 1.5)  # uniform range of platform lengths between gaps (m)
    step_height: List[float] = _pair(0.1, 0.45)  # step height [easiest, hardest] (m)
    step_length: List[float] = _pair(0.8, 1.5)  # uniform range of step block (and spacing) lengths (m)
    hurdle_height_lo: List[float] = _pair(0.1, 0.2)  # lower bound of the hurdle height draw [easiest, hardest] (m)
    hurdle_height_hi: List[float] = _pair(0.15, 0.4)  # upper bound of the hurdle height draw [easiest, hardest] (m)
    hurdle_thickness: List[float] = _pair(0.1, 0.4)  # hurdle bar thickness [easiest, hardest] (m)
    hurdle_spacing: List[float] = _pair(1.2, 2.2)  # uniform range of distances between hurdles (m)
    stone_length_lo: List[float] = _pair(0.9, 0.6)
    """lower bound of the parkour stone length draw [easiest, hardest] (m)"""
    stone_length_hi: List[float] = _pair(1.0, 0.8)
    """upper bound of the parkour stone length draw [easiest, hardest] (m)"""
    stone_gap_lo: List[float] = _pair(-0.1, -0.1)
    """lower bound of the gap between stones [easiest, hardest] (m; negative overlaps)"""
    stone_gap_hi: List[float] = _pair(0.1, 0.4)  # upper bound of the gap between stones [easiest, hardest] (m)
    stone_y_lo: List[float] = _pair(0.2, 0.2)
    """lower bound of the stones' alternating sideways offset [easiest, hardest] (m)"""
    stone_y_hi: List[float] = _pair(0.3, 0.4)
    """upper bound of the stones' alternating sideways offset [easiest, hardest] (m)"""
    stone_incline: List[float] = _pair(0.0, 0.25)  # height change across a stone's width [easiest, hardest] (m)
    stone_width: float = 1.0  # stone width across the track (m)

    def __post_init__(self) -> None:
        unknown = [t for t in self.types if t not in TERRAIN_TYPES]
        if unknown:
            raise ValueError(f"unknown terrain type(s) {unknown}; choose from {list(TERRAIN_TYPES)}")
        if self.num_levels < 1 or not self.types or self.columns_per_type < 1:
            raise ValueError("terrain needs at least one level, one type and one column per type")
        if self.num_levels > DIFFICULTY_LEVELS:
            raise ValueError(
                f"terrain.num_levels={self.num_levels}: the difficulty scale has {DIFFICULTY_LEVELS} levels "
                f"(0..{DIFFICULTY_LEVELS - 1})"
            )
