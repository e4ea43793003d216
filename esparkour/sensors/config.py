"""The sensors' config keys (``sensors``, ``lighting``): plain dataclasses that import nothing heavy.

Why apart from the modules that use them: the command line reads every stage's keys before it loads numba, so it
answers at once. Each field's trailing comment (or the string below it) is its meaning, shown by
``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

EVENT_MODELS = ("linearized", "frame_diff")
RANDOMIZED = ("illumination", "shot_noise_hz", "leak_hz")  # the figures a robot may draw for itself (``*_range``)


@dataclass
class CameraConfig:
    """The Go1 head camera (``sensors/camera.py``): Extreme Parkour renders 106 x 60 at 87 deg horizontal FOV, crops
    ``[:-2, 4:-4]`` and resizes to 58 x 87."""

    width: int = 87  # image width after crop and resize (px)
    height: int = 58  # image height after crop and resize (px)
    render_width: int = 106  # render width before crop and resize, for the intrinsics (px)
    render_height: int = 60  # render height before crop and resize (px)
    crop_columns: int = 4  # columns cropped on each side before the resize
    crop_bottom_rows: int = 2  # rows cropped at the bottom before the resize
    hfov_deg: float = 87.0  # horizontal field of view of the render (deg)
    mount: List[float] = field(default_factory=lambda: [0.27, 0.0, 0.03])  # camera position in the trunk frame (m)
    mount_noise: float = 0.01  # uniform +- per axis of the mount, drawn per robot at reset (m)
    # The bottom row meets flat ground ~0.27 m ahead of the lens and the centre ray ~0.7 m ahead at standing height,
    # so the footholds in front are in view (see tests).
    pitch_deg: float = 25.0  # nominal downward tilt (deg)
    pitch_noise_deg: float = 5.0  # uniform +- of the tilt, drawn per robot at reset (deg)
    max_depth: float = 2.0  # depth clip: farther (or nothing) reads this (m)
    period_steps: int = 5  # policy steps between camera frames (5: 10 Hz)

    def intrinsics(self) -> tuple[float, float, float, float]:
        """fx, fy, cx, cy of the final image in pixels."""
        f = (self.render_width / 2) / math.tan(math.radians(self.hfov_deg) / 2)
        fx = f * self.width / (self.render_width - 2 * self.crop_columns)
        return fx, f, self.width / 2, self.render_height / 2


@dataclass
class ShadingConfig:
    """The synthetic brightness (``sensors/intensity.py``): sun shading times a procedural albedo."""

    sun_elevation_deg: float = 50.0  # sun elevation (deg)
    sun_azimuth_deg: float = 30.0  # sun azimuth from +x (the running direction) towards +y (deg)
    ambient: float = 0.35  # ambient share of the light
    sky: float = 0.9  # brightness of rays that hit nothing
    albedo_min: float = 0.15  # darkest albedo of the procedural texture
    albedo_max: float = 0.85  # brightest albedo of the procedural texture
    coarse_cell: float = 0.25  # cell size of the texture's coarse octave (m)
    fine_cell: float = 0.06  # cell size of the texture's fine octave (m)
    seed: int = 0  # texture seed


@dataclass
class EventCameraConfig:
    """The event-camera simulators (``sensors/events.py``)."""

    model: str = "linearized"
    """`linearized` (the paper's, from one frame and the flow) or `frame_diff` (exact reference)"""
    threshold_pos: float = 0.3  # contrast threshold C+ in log units (CARLA 0.3; v2e 0.2; ESIM 0.5-1)
    threshold_neg: float = 0.3  # contrast threshold C- in log units
    threshold_sigma: float = 0.03  # per-pixel threshold mismatch (relative; DESIGN 0.02-0.05)
    refractory_s: float = 0.0005  # refractory period (s; v2e's)
    log_eps: float = 1.0e-4  # eps in L = log(clip(I, floor, full_scale) + eps)
    dynamic_range_db: float = 120.0  # dynamic range: the floor is full_scale / 10^(dB/20)
    full_scale: float = 100.0  # brightest representable intensity (normal daylight is about 0.1-1)
    internal_period_steps: int = 1  # `frame_diff`: policy steps between internal renders (1: 50 Hz)
    window_s: float = 0.1  # event window per count frame (s)
    seed: int = 0  # seed of the event noise and mismatch


@dataclass
class SensorConfig:
    """The head camera, the synthetic brightness and the event camera (``sensors/``). See docs/sensors.md."""

    depth: bool = False  # add the `depth` observation group (N, 58*87), metres, 0 is a hole
    events: bool = False  # add the `events` observation group (N, 2*58*87), counts per 100 ms window
    event_bins: int = 0
    """> 0: the `events` group holds that many binary time-bin maps instead (distill and evaluate set it to T for
    `time_bins` students)"""
    camera: CameraConfig = field(default_factory=CameraConfig)
    shading: ShadingConfig = field(default_factory=ShadingConfig)
    event_camera: EventCameraConfig = field(default_factory=EventCameraConfig)

    def __post_init__(self) -> None:
        if self.event_camera.model not in EVENT_MODELS:
            raise ValueError(f"sensors.event_camera.model={self.event_camera.model!r}; choose from {EVENT_MODELS}")
        if not 1 <= self.event_camera.internal_period_steps <= self.camera.period_steps:
            raise ValueError(
                f"sensors.event_camera.internal_period_steps must be in 1..{self.camera.period_steps} "
                "(renders at or above the camera rate)"
            )

    @property
    def enabled(self) -> bool:
        return self.depth or self.events

    def binary(self, group: str) -> bool:
        """Whether every value of observation group ``group`` is 0 or 1 (time-bin event maps)."""
        return group == "events" and self.event_bins > 0


@dataclass
class LightingConfig:
    """What the light does to each sensor (``sensors/lighting.py``), set by the ``lighting`` group."""

    name: str = "normal"  # condition name (`normal`, `overexposed`, `underexposed`, `high_speed`, `randomized`)
    illumination: float = 1.0  # scene irradiance relative to normal daylight
    speed_scale: float = 1.0  # multiplies the commanded speed (`high_speed`: 1.5)
    shot_noise_hz: float = 0.001  # event camera shot noise per pixel (Hz)
    leak_hz: float = 0.01  # event camera leak events per pixel (Hz)
    # depth camera: signal = illumination * brightness / exposure_reference, valid in [dark_limit, 1]
    exposure_reference: float = 1.0
    """depth camera: signal = illumination x brightness / this (exposure tuned for normal light)"""
    depth_dynamic_range_db: float = 60.0  # depth camera dynamic range (dB)
    glare_dropout: float = 0.9  # probability that a saturated pixel returns no depth
    dark_dropout: float = 0.9  # probability that a pixel below the dark limit returns no depth
    depth_noise: float = 0.005  # depth noise sigma = this x z^2 / sqrt(signal) (m), the stereo error model
    exposure_s: float = 0.0  # frame-sensor exposure for motion blur (s; 0: none)
    # per-robot randomisation (``lighting=randomized``): where a range [low, high] is set, each robot draws its own
    # value log-uniformly from it at every reset, in place of the fixed value above, so one distillation sees
    # daylight, glare and dusk side by side
    illumination_range: Optional[List[float]] = None
    """`randomized`: each robot draws its illumination log-uniformly in [low, high] at every reset"""
    shot_noise_hz_range: Optional[List[float]] = None  # `randomized`: per-robot range of the shot noise rate (Hz)
    leak_hz_range: Optional[List[float]] = None  # `randomized`: per-robot range of the leak rate (Hz)
    noise_follows_light: bool = False
    """a robot draws only its illumination; its shot noise and leak sit as far up their ranges (log scale) as its
    light sits below 1.0 toward the illumination range's low end, as a real sensor's noise rises in the dark"""

    def __post_init__(self) -> None:
        for name in RANDOMIZED:
            bounds = getattr(self, f"{name}_range")
            if bounds is not None and (len(bounds) != 2 or not 0 < bounds[0] <= bounds[1]):
                raise ValueError(f"lighting.{name}_range={list(bounds)}: give [low, high] with 0 < low <= high")
        if self.noise_follows_light and not (self.illumination_range and self.illumination_range[0] < 1.0):
            raise ValueError(
                f"lighting.noise_follows_light needs an illumination_range reaching below 1.0 "
                f"(got {self.illumination_range})"
            )
