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

import numpy as np

from esparkour.sensors.config import RANDOMIZED, LightingConfig


class RobotLighting:
    """Each robot's illumination and event-noise rates (N,): the condition's fixed values, or per-robot draws."""

    def __init__(self, cfg: LightingConfig, num_envs: int):
        self.noise_follows_light = cfg.noise_follows_light
        self.ranges = {}
        for name in RANDOMIZED:
            bounds = getattr(cfg, f"{name}_range")
            if bounds is not None:  # checked by LightingConfig
                self.ranges[name] = np.log(np.asarray(bounds, dtype=np.float64))
        self.values = {name: np.full(num_envs, float(getattr(cfg, name))) for name in RANDOMIZED}

    def draw(self, ids: np.ndarray, rng: np.random.Generator) -> None:
        """New lighting for robots ``ids`` (their episode starts); fixed conditions stay as they are."""
        if not self.noise_follows_light:
            for name, (low, high) in self.ranges.items():
                self.values[name][ids] = np.exp(rng.uniform(low, high, len(ids)))
            return
        darkest, brightest = self.ranges["illumination"]
        log_light = rng.uniform(darkest, brightest, len(ids))
        self.values["illumination"][ids] = np.exp(log_light)
        dark = np.clip(log_light / darkest, 0.0, 1.0)  # 0 at normal light (log 1 = 0) or brighter, 1 at the darkest
        for name in RANDOMIZED[1:]:
            if name in self.ranges:
                low, high = self.ranges[name]
                self.values[name][ids] = np.exp(low + dark * (high - low))

    @property
    def illumination(self) -> np.ndarray:
        return self.values["illumination"]

    @property
    def shot_noise_hz(self) -> np.ndarray:
        return self.values["shot_noise_hz"]

    @property
    def leak_hz(self) -> np.ndarray:
        return self.values["leak_hz"]
