"""Lighting conditions and what they do to each sensor (the ``lighting`` Hydra group).

Sources for the figures (DESIGN section 5):
* Dynamic range: event cameras >= 120 dB (the paper's Table I; DAVIS/Prophesee datasheets), frame and
  active-stereo depth cameras about 60 dB. 60 dB is a 1000:1 usable signal range around the exposure.
* Event noise: shot noise 0.001 Hz/px in good light up to ~5 Hz/px in low light, about 4x more on
  dark pixels; leak 0.01-0.1 Hz (v2e, Hu et al. 2021).
* Active stereo (RealSense D435): depth holes (zeros) under glare and sunlight that wash out the IR
  pattern, and on very dark or low-texture surfaces; error grows with depth squared (~2 % at 2 m).
* Frame sensors integrate over an exposure: at speed, depth edges smear along the image motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np


@dataclass
class LightingConfig:
    name: str = "normal"
    illumination: float = 1.0  # scene irradiance relative to normal daylight
    speed_scale: float = 1.0  # multiplies the commanded speed (high_speed)
    # event camera
    shot_noise_hz: float = 0.001  # per pixel
    leak_hz: float = 0.01
    # depth camera: signal = illumination * brightness / exposure_reference, valid in [dark_limit, 1]
    exposure_reference: float = 1.0  # auto-exposure tuned for normal light
    depth_dynamic_range_db: float = 60.0
    glare_dropout: float = 0.9  # probability that a saturated pixel returns no depth
    dark_dropout: float = 0.9  # probability that a pixel below the dark limit returns no depth
    depth_noise: float = 0.005  # sigma = depth_noise * z^2 / sqrt(signal) (m), stereo error model
    exposure_s: float = 0.0  # frame-sensor exposure for motion blur (0: none)
    # per-robot randomisation (``lighting=randomized``): where a range [low, high] is set, each robot draws its own
    # value log-uniformly from it at every reset, in place of the fixed value above, so one distillation sees
    # daylight, glare and dusk side by side
    illumination_range: Optional[List[float]] = None
    shot_noise_hz_range: Optional[List[float]] = None
    leak_hz_range: Optional[List[float]] = None


RANDOMIZED = ("illumination", "shot_noise_hz", "leak_hz")  # the figures a robot may draw for itself


class RobotLighting:
    """Each robot's illumination and event-noise rates (N,): the condition's fixed values, or per-robot draws."""

    def __init__(self, cfg: LightingConfig, num_envs: int):
        self.ranges = {}
        for name in RANDOMIZED:
            bounds = getattr(cfg, f"{name}_range")
            if bounds is None:
                continue
            if len(bounds) != 2 or not 0 < bounds[0] <= bounds[1]:
                raise ValueError(f"lighting.{name}_range={list(bounds)}: give [low, high] with 0 < low <= high")
            self.ranges[name] = np.log(np.asarray(bounds, dtype=np.float64))
        self.values = {name: np.full(num_envs, float(getattr(cfg, name))) for name in RANDOMIZED}

    def draw(self, ids: np.ndarray, rng: np.random.Generator) -> None:
        """New lighting for robots ``ids`` (their episode starts); fixed conditions stay as they are."""
        for name, (low, high) in self.ranges.items():
            self.values[name][ids] = np.exp(rng.uniform(low, high, len(ids)))

    @property
    def illumination(self) -> np.ndarray:
        return self.values["illumination"]

    @property
    def shot_noise_hz(self) -> np.ndarray:
        return self.values["shot_noise_hz"]

    @property
    def leak_hz(self) -> np.ndarray:
        return self.values["leak_hz"]
