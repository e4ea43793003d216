"""The robot's head sensors as the env uses them: 10 Hz depth frames and event count frames.

Every ``camera.period_steps`` policy steps the suite casts the camera rays of all robots at once
(``raycast.cast_rays``), shades the hits (``intensity``), and turns them into a depth frame and an
event frame. The frame_diff event model also renders every ``event_camera.internal_period_steps``
steps in between. Disabled sensors cost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from esparkour.sensors.camera import camera_poses, pixel_directions, quat_to_matrix
from esparkour.sensors.config import (
    LightingConfig,
    SensorConfig,
)
from esparkour.sensors.depth import degrade_depth
from esparkour.sensors.events import (
    FrameDiffEventModel,
    LinearizedEventModel,
    log_intensity,
    time_bins,
)
from esparkour.sensors.flow import CAM_TO_OPTICAL, camera_twist, optical_flow
from esparkour.sensors.intensity import render_intensity
from esparkour.sensors.lighting import RobotLighting
from esparkour.sensors.raycast import box_arrays, cast_rays
from esparkour.world.state import RobotState
from esparkour.world.terrain import FLOOR_Z, TerrainLayout


@dataclass
class Render:
    """One render of every robot's view (pixels flattened row-major)."""

    ray_length: np.ndarray  # (N, R)
    depth: np.ndarray  # (N, R) z-depth, max_depth where nothing was hit
    intensity: np.ndarray  # (N, R)
    flow: np.ndarray  # (N, R, 2) pixels/s


class SensorSuite:
    def __init__(
        self, cfg: SensorConfig, lighting: LightingConfig, layout: TerrainLayout, num_envs: int, seed: int = 0
    ):
        self.cfg, self.lighting, self.num_envs = cfg, lighting, num_envs
        cam = cfg.camera
        self.shape = (cam.height, cam.width)
        self.rng = np.random.default_rng(seed + 7919)
        self.light = RobotLighting(lighting, num_envs)
        self.light.draw(np.arange(num_envs), self.rng)
        self.directions = np.ascontiguousarray(pixel_directions(cam))
        self.bearings = self.directions @ CAM_TO_OPTICAL.T
        self.fx, self.fy, _, _ = cam.intrinsics()
        self.boxes = box_arrays(layout.boxes.center, layout.boxes.half, layout.boxes.roll)
        self.pitch = np.full(num_envs, np.radians(cam.pitch_deg))
        self.mount = np.tile(np.asarray(cam.mount, dtype=np.float64), (num_envs, 1))
        ev = cfg.event_camera
        model = LinearizedEventModel if ev.model == "linearized" else FrameDiffEventModel
        self.event_model = model(ev, num_envs, *self.shape)
        self.depth_frame = np.zeros((num_envs,) + self.shape, np.float32)
        self.event_frame = np.zeros((num_envs, 2) + self.shape, np.float32)
        self._pending = np.zeros_like(self.event_frame)  # frame_diff events of the current window
        self.event_obs = self._event_obs()  # the events group, rebuilt once per frame (not every step)
        self.last_render: Render | None = None
        self.new_frame = False  # True right after a step that produced frames
        self.steps = 0

    def reset(self, ids: np.ndarray) -> None:
        cam = self.cfg.camera
        self.light.draw(ids, self.rng)
        self.pitch[ids] = np.radians(
            cam.pitch_deg + self.rng.uniform(-cam.pitch_noise_deg, cam.pitch_noise_deg, len(ids))
        )
        self.mount[ids] = np.asarray(cam.mount) + self.rng.uniform(-cam.mount_noise, cam.mount_noise, (len(ids), 3))
        if isinstance(self.event_model, FrameDiffEventModel):
            self.event_model.reset(ids)
            self._pending[ids] = 0.0

    def render(self, state: RobotState) -> Render:
        cam = self.cfg.camera
        origin, rot = camera_poses(cam, state.base_pos, state.base_quat, self.pitch, self.mount)
        length, normal, points = cast_rays(
            origin, rot, self.directions, **self.boxes, floor_z=FLOOR_Z, max_dist=cam.max_depth
        )
        hit = length < cam.max_depth
        intensity = render_intensity(self.cfg.shading, points, normal, hit, self.light.illumination)
        lin, ang = camera_twist(
            rot, state.lin_vel_world, state.ang_vel_body, quat_to_matrix(state.base_quat), self.mount
        )
        far_length = np.where(hit, length, 1e3)
        flow = optical_flow(self.bearings, far_length, lin, ang, self.fx, self.fy)
        depth = np.where(hit, length * self.directions[:, 0], cam.max_depth).astype(np.float32)
        return Render(length, depth, intensity, flow)

    def step(self, state: RobotState) -> bool:
        """Advance one policy step; returns True when new frames were produced this step."""
        self.new_frame = False
        if not self.cfg.enabled:
            return False
        cam, ev = self.cfg.camera, self.cfg.event_camera
        frame_now = self.steps % cam.period_steps == 0
        internal_now = isinstance(self.event_model, FrameDiffEventModel) and self.steps % ev.internal_period_steps == 0
        self.steps += 1
        if not (frame_now or internal_now):
            return False
        r = self.render(state)
        self.last_render = r
        img = lambda a: a.reshape((self.num_envs,) + self.shape + a.shape[2:])  # noqa: E731
        log_i = log_intensity(ev, img(r.intensity))
        if internal_now and self.cfg.events:
            self._pending += self.event_model.render(log_i, ev.internal_period_steps * ev.window_s / cam.period_steps)
        if not frame_now:
            return False
        if self.cfg.events:
            if isinstance(self.event_model, LinearizedEventModel):
                counts = self.event_model.window(log_i, img(r.flow), ev.window_s)
            else:
                counts, self._pending = self._pending, np.zeros_like(self._pending)
            self.event_frame = self.event_model.noise(
                counts, log_i, ev.window_s, self.light.shot_noise_hz, self.light.leak_hz
            )
            self.event_obs = self._event_obs()
        if self.cfg.depth:
            self.depth_frame = degrade_depth(
                img(r.depth), img(r.intensity), img(r.flow), self.lighting, cam.max_depth, self.rng
            )
        self.new_frame = True
        return True

    def _event_obs(self) -> np.ndarray:
        frames = time_bins(self.event_frame, self.cfg.event_bins) if self.cfg.event_bins > 0 else self.event_frame
        return frames.reshape(self.num_envs, -1)

    def observations(self) -> dict[str, np.ndarray]:
        groups = {}
        if self.cfg.depth:
            groups["depth"] = self.depth_frame.reshape(self.num_envs, -1)
        if self.cfg.events:
            groups["events"] = self.event_obs
        return groups
