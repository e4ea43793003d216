"""The Unitree Go1 model: its MJCF, PD gains and limits, and the joint bookkeeping the env needs."""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from typing import List

import mujoco
import numpy as np

LEGS = ("FR", "FL", "RR", "RL")
JOINTS = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in ("hip", "thigh", "calf"))


@dataclass
class RobotConfig:
    """Go1 figures from DESIGN section 2; gains and limits are written into the model at load time."""

    name: str = "go1"
    mjcf: str = "go1.xml"  # file in esparkour/world/assets, or an absolute path
    kp: float = 40.0
    kd: float = 1.0
    action_scale: float = 0.25
    action_clip: float = 4.8  # |action| bound, in units of action_scale rad
    torque_limits: List[float] = field(default_factory=lambda: [23.7, 23.7, 35.55])  # hip, thigh, calf (N m)
    velocity_limits: List[float] = field(default_factory=lambda: [30.1, 30.1, 20.06])  # rad/s
    default_hip: List[float] = field(default_factory=lambda: [-0.1, 0.1, -0.1, 0.1])  # FR, FL, RR, RL
    default_thigh: List[float] = field(default_factory=lambda: [0.8, 0.8, 1.0, 1.0])
    default_calf: List[float] = field(default_factory=lambda: [-1.5, -1.5, -1.5, -1.5])
    spawn_height: float = 0.32
    foot_friction: float = 1.0
    penalised_contact_bodies: List[str] = field(default_factory=lambda: ["trunk", "thigh", "calf", "hip"])

    def default_pose(self) -> np.ndarray:
        """(12,) default joint angles in JOINTS order."""
        return np.stack([self.default_hip, self.default_thigh, self.default_calf], axis=1).reshape(-1).astype(np.float64)

    def per_joint(self, values: List[float]) -> np.ndarray:
        """Expand a (hip, thigh, calf) triple to the 12 joints."""
        return np.tile(np.asarray(values, dtype=np.float64), len(LEGS))


def robot_spec(cfg: RobotConfig) -> mujoco.MjSpec:
    """Load the robot MJCF and write the configured gains and torque limits into its actuators."""
    path = cfg.mjcf
    if "/" not in path:
        path = str(resources.files("esparkour.world") / "assets" / path)
    try:
        spec = mujoco.MjSpec.from_file(path)
    except (ValueError, FileNotFoundError) as err:
        raise ValueError(f"robot.mjcf: cannot load {path}: {err}") from err
    limits = dict(zip(("hip", "thigh", "calf"), cfg.torque_limits))
    for act in spec.actuators:
        part = act.name.split("_")[1]
        act.gainprm[0] = cfg.kp
        act.biasprm[1] = -cfg.kp
        act.biasprm[2] = -cfg.kd
        act.forcerange = [-limits[part], limits[part]]
    for geom in spec.geoms:
        if geom.name.endswith("_foot"):
            geom.friction[0] = cfg.foot_friction
    return spec
