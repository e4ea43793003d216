"""The Unitree Go1 model: its MJCF, PD gains and limits, and the joint bookkeeping the env needs."""

from __future__ import annotations

from importlib import resources

import mujoco
import numpy as np

from esparkour.world.config import RobotConfig

LEGS = ("FR", "FL", "RR", "RL")
JOINTS = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in ("hip", "thigh", "calf"))


def default_pose(cfg: RobotConfig) -> np.ndarray:
    """(12,) the robot's default joint angles in JOINTS order."""
    return np.stack([cfg.default_hip, cfg.default_thigh, cfg.default_calf], axis=1).reshape(-1).astype(np.float64)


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
