"""Build a ParkourEnv from a composed experiment config, and the world evaluation pins it to."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf, open_dict

from esparkour.envs.parkour_env import ParkourEnv
from esparkour.errors import UserError


def make_env(cfg: DictConfig, num_envs: int | None = None) -> ParkourEnv:
    """The env a stage config describes; bad values surface as a UserError naming them.

    The lighting condition's ``speed_scale`` (high_speed) multiplies the commanded speeds.
    """
    env = OmegaConf.to_object(cfg.env)
    lighting = OmegaConf.to_object(cfg.lighting)
    commands = env.commands
    commands.speed_range = [v * lighting.speed_scale for v in commands.speed_range]
    if commands.fixed_speed is not None:
        commands.fixed_speed *= lighting.speed_scale
    try:
        return ParkourEnv(
            num_envs=int(num_envs if num_envs is not None else cfg.num_envs),
            env=env,
            robot=OmegaConf.to_object(cfg.robot),
            terrain=OmegaConf.to_object(cfg.terrain),
            sim=OmegaConf.to_object(cfg.sim),
            seed=int(cfg.seed),
            sensors=OmegaConf.to_object(cfg.sensors),
            lighting=lighting,
        )
    except ValueError as err:
        raise UserError(str(err)) from err


def evaluation_config(cfg: DictConfig) -> DictConfig:
    """The stage config with the world pinned for evaluation: fixed level, speed and nominal physics, and
    ``evaluate.tracks`` tracks of each type (the robots of a type are spread evenly over them)."""
    ev = OmegaConf.to_object(cfg.evaluate)  # checks its keys (``EvaluateConfig``)
    cfg = cfg.copy()
    with open_dict(cfg):
        cfg.terrain.seed = ev.terrain_seed
        cfg.terrain.columns_per_type = ev.tracks
        cfg.env.curriculum.fixed_level = ev.level
        cfg.env.commands.fixed_speed = ev.speed
        cfg.env.randomization.push_interval_s = 0.0
        cfg.sim.exact_motor_energy = True  # energy per substep, for the motor-energy tables
        cfg.env.termination.stall_s = 0.0  # a robot may stand: it just does not succeed
    return cfg
