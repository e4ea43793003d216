"""Build a ParkourEnv from a composed experiment config."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from esparkour.envs.parkour_env import ParkourEnv
from esparkour.errors import UserError


def make_env(cfg: DictConfig, num_envs: int | None = None) -> ParkourEnv:
    """The env a stage config describes; bad values surface as a UserError naming them."""
    try:
        return ParkourEnv(
            num_envs=int(num_envs if num_envs is not None else cfg.num_envs),
            env=OmegaConf.to_object(cfg.env),
            robot=OmegaConf.to_object(cfg.robot),
            terrain=OmegaConf.to_object(cfg.terrain),
            sim=OmegaConf.to_object(cfg.sim),
            seed=int(cfg.seed),
        )
    except ValueError as err:
        raise UserError(str(err)) from err
