"""Compile the robot and a generated terrain into one MuJoCo model."""

from __future__ import annotations

import mujoco
import numpy as np

from esparkour.world.config import RobotConfig
from esparkour.world.robot import robot_spec
from esparkour.world.terrain import FLOOR_Z, TerrainLayout

TERRAIN_GROUP = 0  # geom group of terrain geoms (cameras and ray casts see only these)


def build_scene(robot: RobotConfig, layout: TerrainLayout, dt: float) -> mujoco.MjModel:
    """Robot MJCF plus one static box per terrain box, a floor plane and a light."""
    spec = robot_spec(robot)
    spec.option.timestep = dt
    world = spec.worldbody
    tex = spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.45, 0.42, 0.38],
        rgb2=[0.55, 0.52, 0.47],
    )
    spec.add_material(name="terrain", textures=["", "grid"], texrepeat=[4, 4], texuniform=True)
    del tex
    extent = np.array([layout.num_levels * layout.config.length, layout.num_cols * layout.config.width])
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[extent[0] / 2 + 20, extent[1] / 2 + 20, 0.1],
        pos=[extent[0] / 2, extent[1] / 2, FLOOR_Z],
        contype=1,
        conaffinity=2,
        group=TERRAIN_GROUP,
        material="terrain",
    )
    b = layout.boxes
    for k in range(len(b.roll)):
        roll = float(b.roll[k])
        world.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=b.half[k],
            pos=b.center[k],
            quat=[np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0],
            contype=1,
            conaffinity=2,
            group=TERRAIN_GROUP,
            material="terrain",
        )
    world.add_light(
        pos=[extent[0] / 2, extent[1] / 2, 30.0], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    return spec.compile()
