"""What a recording holds: the static scene (robot shapes, nearby terrain) and one step of one robot."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from esparkour.world.robot import JOINTS
from esparkour.world.scene import TERRAIN_GROUP

SHAPES = {
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
}


@dataclass
class Shape:
    body: str
    kind: str  # box | sphere | capsule | cylinder
    size: np.ndarray  # full extents (m) along the shape's own axes
    pos: np.ndarray  # in the body frame
    quat: np.ndarray  # wxyz, in the body frame


@dataclass
class Scene:
    bodies: list[str]  # robot bodies, in model order
    body_ids: np.ndarray
    shapes: list[Shape]
    terrain_center: np.ndarray  # (M, 3) boxes of the robot's track and its surroundings
    terrain_half: np.ndarray
    terrain_roll: np.ndarray
    start: np.ndarray  # (3,) the robot's spawn point on its track: where a viewer's eye first looks


@dataclass
class Step:
    """One recorded policy step of one robot."""

    time_s: float
    body_pos: np.ndarray  # (B, 3) world
    body_quat: np.ndarray  # (B, 4) wxyz
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    torque: np.ndarray
    action: np.ndarray
    target: np.ndarray
    reward: float
    reward_terms: dict[str, float]
    terrain_level: int
    depth: np.ndarray | None = None  # (H, W) when the camera produced a frame this step
    events: np.ndarray | None = None  # (2, H, W) counts
    event_list: np.ndarray | None = None  # structured (x, y, t, p)
    episode_end: dict | None = None
    extra: dict = field(default_factory=dict)


def robot_scene(model: mujoco.MjModel, layout, env_origin: np.ndarray) -> Scene:
    """Robot shapes from the model, and the terrain boxes within the robot's 18 x 4 m track (plus a margin)."""
    bodies, ids, shapes = [], [], []
    for b in range(1, model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        bodies.append(name)
        ids.append(b)
    for g in range(model.ngeom):
        geom_type = int(model.geom_type[g])  # a numpy int32 never equals an mjtGeom key: uncast, no shape was kept
        if model.geom_group[g] == TERRAIN_GROUP or model.geom_bodyid[g] == 0 or geom_type not in SHAPES:
            continue
        kind, s = SHAPES[geom_type], model.geom_size[g]
        size = {
            "box": 2 * s,
            "sphere": np.full(3, 2 * s[0]),
            "capsule": np.array([2 * s[0], 2 * s[0], 2 * s[1] + 2 * s[0]]),
            "cylinder": np.array([2 * s[0], 2 * s[0], 2 * s[1]]),
        }[kind]
        shapes.append(
            Shape(
                mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]),
                kind,
                size,
                model.geom_pos[g].copy(),
                model.geom_quat[g].copy(),
            )
        )
    cfg, b = layout.config, layout.boxes
    lo = np.array([env_origin[0] - 2.0, env_origin[1] - cfg.width / 2 - 1.0])
    hi = np.array([env_origin[0] + cfg.length, env_origin[1] + cfg.width / 2 + 1.0])
    near = np.all((b.center[:, :2] > lo) & (b.center[:, :2] < hi), axis=1) & (b.half[:, 0] < cfg.length)
    return Scene(
        bodies, np.asarray(ids), shapes, b.center[near], b.half[near], b.roll[near], np.array(env_origin, dtype=float)
    )


def joint_names() -> list[str]:
    return list(JOINTS)
