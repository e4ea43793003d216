"""Event-camera simulators on plain arrays, usable outside the env.

Both models emit an event of polarity p at a pixel each time its log brightness L = log(I + eps)
moves by one contrast threshold C_p from that pixel's reference level (DVS principle):

* ``LinearizedEventModel`` (the paper's, after Cao et al. 2024): from one frame and the optical
  flow, dL ~ -grad(L) . v dt over the window; n = floor(|dL| / C_p) events of the sign of dL.
* ``FrameDiffEventModel`` (ESIM / v2e style, the exact reference): keeps per-pixel reference
  levels and fires on every threshold crossing between consecutive renders (several per interval).

Both add per-pixel threshold mismatch, a refractory period, shot noise and leak events, and return
count frames (N, 2, H, W): channel 0 positive, channel 1 negative events. ``event_list`` turns count
frames into (x, y, t, p) lists for recording.
"""

from __future__ import annotations

import numpy as np

from esparkour.sensors.config import EventCameraConfig


def log_intensity(cfg: EventCameraConfig, intensity: np.ndarray) -> np.ndarray:
    """Log brightness inside the sensor's dynamic range (clipped at full scale and at its dark floor)."""
    floor = cfg.full_scale * 10 ** (-cfg.dynamic_range_db / 20)
    return np.log(np.clip(intensity, floor, cfg.full_scale) + cfg.log_eps)


def _diff(a: np.ndarray, axis: int) -> np.ndarray:
    """Central differences along ``axis`` (one-sided at the borders; zero on a one-pixel axis)."""
    out = np.zeros_like(a)
    n = a.shape[axis]
    if n < 2:
        return out
    take = lambda lo, hi: np.take(a, np.arange(lo, hi), axis=axis)  # noqa: E731
    idx = [slice(None)] * a.ndim
    idx[axis] = slice(1, n - 1)
    out[tuple(idx)] = (take(2, n) - take(0, n - 2)) / 2
    idx[axis] = slice(0, 1)
    out[tuple(idx)] = take(1, 2) - take(0, 1)
    idx[axis] = slice(n - 1, n)
    out[tuple(idx)] = take(n - 1, n) - take(n - 2, n - 1)
    return out


def image_gradient(log_i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel brightness gradient (d/dcolumn, d/drow) of images (N, H, W)."""
    return _diff(log_i, 2), _diff(log_i, 1)


class _EventModel:
    """Shared state: per-pixel thresholds (fixed mismatch) and noise."""

    def __init__(self, cfg: EventCameraConfig, num_envs: int, height: int, width: int):
        self.cfg, self.shape = cfg, (num_envs, height, width)
        self.rng = np.random.default_rng(cfg.seed)
        mismatch = lambda: np.clip(1 + cfg.threshold_sigma * self.rng.standard_normal(self.shape), 0.5, 1.5)  # noqa: E731
        self.c_pos = (cfg.threshold_pos * mismatch()).astype(np.float32)
        self.c_neg = (cfg.threshold_neg * mismatch()).astype(np.float32)

    def max_per_interval(self, interval_s: float) -> int:
        """The refractory period caps how many events one pixel can emit in an interval."""
        return int(interval_s / self.cfg.refractory_s) + 1 if self.cfg.refractory_s > 0 else np.iinfo(np.int32).max

    def noise(
        self, counts: np.ndarray, log_i: np.ndarray, window_s: float, shot_hz, leak_hz, dark_boost: float = 4.0
    ) -> np.ndarray:
        """Add shot noise (both polarities) and leak events (positive) to count frames (N, 2, H, W).

        ``shot_hz`` and ``leak_hz`` are per-pixel rates, one for every robot or one per robot (N,). Pixels
        darker than their image's mean log brightness get ``dark_boost`` times the shot rate of the brighter ones
        (DESIGN section 5), scaled by each image's dark share so that its mean shot rate is ``shot_hz`` whatever
        that share is.
        """
        n = counts.shape[0]
        shot = np.broadcast_to(np.asarray(shot_hz, dtype=np.float64), (n,))
        leak = np.broadcast_to(np.asarray(leak_hz, dtype=np.float64), (n,))
        if not (shot > 0).any() and not (leak > 0).any():
            return counts
        dark = log_i < log_i.mean(axis=(1, 2), keepdims=True)
        bright_weight = 1 / (1 + (dark_boost - 1) * dark.mean(axis=(1, 2)))  # the bright pixels' share of shot_hz
        for channel, channel_leak in ((0, leak), (1, np.zeros(n))):
            flat = np.zeros(dark.size)
            for mask, weight in ((dark, dark_boost * bright_weight), (~dark, bright_weight)):
                flat += self._scatter_poisson(mask, (shot / 2 * weight + channel_leak) * window_s)
            counts[:, channel] += flat.reshape(counts[:, channel].shape).astype(counts.dtype)
        return counts

    def _scatter_poisson(self, mask: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Per-pixel Poisson counts of mean ``lam[robot]`` on the pixels ``mask`` (N, H, W) marks, flattened.

        The same in law as one draw per pixel, at the cost of the events: each robot's Poisson total over its
        marked pixels, scattered uniformly over them."""
        pixels = np.flatnonzero(mask)  # grouped by robot, since the robot is the slowest axis
        per_robot = mask.reshape(len(lam), -1).sum(1)
        totals = self.rng.poisson(lam * per_robot)
        robot = np.repeat(np.arange(len(lam)), totals)
        start = np.concatenate([[0], np.cumsum(per_robot)[:-1]])
        picks = start[robot] + (self.rng.random(len(robot)) * per_robot[robot]).astype(np.int64)
        return np.bincount(pixels[picks], minlength=mask.size)


class LinearizedEventModel(_EventModel):
    """dL = -grad(L) . flow * window from a single frame (no state between windows)."""

    def window(self, log_i: np.ndarray, flow: np.ndarray, window_s: float) -> np.ndarray:
        """Count frames (N, 2, H, W) for log brightness (N, H, W) and flow (N, H, W, 2) in px/s."""
        gx, gy = image_gradient(log_i)
        dl = -(gx * flow[..., 0] + gy * flow[..., 1]) * window_s
        cap = self.max_per_interval(window_s)
        counts = np.zeros((log_i.shape[0], 2) + log_i.shape[1:], dtype=np.float32)
        counts[:, 0] = np.minimum(np.floor(np.maximum(dl, 0) / self.c_pos), cap)
        counts[:, 1] = np.minimum(np.floor(np.maximum(-dl, 0) / self.c_neg), cap)
        return counts


class FrameDiffEventModel(_EventModel):
    """Per-pixel reference levels; every crossing between consecutive renders fires."""

    def __init__(self, cfg: EventCameraConfig, num_envs: int, height: int, width: int):
        super().__init__(cfg, num_envs, height, width)
        self.reference = np.zeros(self.shape, dtype=np.float32)
        self.initialised = np.zeros(num_envs, dtype=bool)

    def reset(self, ids: np.ndarray) -> None:
        """Forget the reference of robots ``ids``: their next render only sets it (no events)."""
        self.initialised[ids] = False

    def render(self, log_i: np.ndarray, interval_s: float) -> np.ndarray:
        """Events (N, 2, H, W) between the previous render and this one, ``interval_s`` later."""
        fresh = ~self.initialised
        self.reference[fresh] = log_i[fresh]
        self.initialised[:] = True
        diff = log_i - self.reference
        cap = self.max_per_interval(interval_s)
        n_pos = np.minimum(np.floor(np.maximum(diff, 0) / self.c_pos), cap)
        n_neg = np.minimum(np.floor(np.maximum(-diff, 0) / self.c_neg), cap)
        self.reference += n_pos * self.c_pos - n_neg * self.c_neg
        counts = np.stack([n_pos, n_neg], axis=1).astype(np.float32)
        counts[fresh] = 0.0
        return counts


def time_bins(counts: np.ndarray, bins: int) -> np.ndarray:
    """Count frames (N, 2, H, W) -> binary event maps (N, bins, 2, H, W): the window cut into ``bins``
    equal time bins, a pixel set in a bin if it fired there.

    A count frame knows how many events a pixel emitted, not when; they are spread evenly over the
    window (the linearized model's constant rate), bin k getting floor((k+1) n / bins) - floor(k n / bins).
    """
    # a pixel of n >= bins events fires in every bin, so bin k fires where min(n, bins) is one of the counts whose rule
    # sets it: a few comparisons of small integers, 3x faster than the rule on every pixel (6.7 ms of a 22 ms frame for
    # 32 robots at T = 4)
    n = np.minimum(counts, bins).astype(np.uint8)
    out = np.empty((counts.shape[0], bins) + counts.shape[1:], np.float32)
    for k in range(bins):
        firing = [m for m in range(1, bins + 1) if ((k + 1) * m) // bins > (k * m) // bins]
        out[:, k] = n > 0 if len(firing) == bins else np.isin(n, firing)
    return out


def event_list(counts: np.ndarray, t0: float, duration: float, rng: np.random.Generator) -> np.ndarray:
    """Events of one count frame (2, H, W) as a structured array (x, y, t, p), sorted by time.

    Timestamps are spread uniformly at random inside [t0, t0 + duration): a count frame knows how many
    events a pixel emitted in the interval, not when.
    """
    n = counts.astype(np.int64)
    pol, ys, xs = np.nonzero(n)
    reps = n[pol, ys, xs]
    out = np.empty(int(reps.sum()), dtype=[("x", np.uint16), ("y", np.uint16), ("t", np.float64), ("p", np.int8)])
    out["x"] = np.repeat(xs, reps)
    out["y"] = np.repeat(ys, reps)
    out["p"] = np.where(np.repeat(pol, reps) == 0, 1, -1)
    out["t"] = t0 + rng.random(len(out)) * duration
    return np.sort(out, order="t")
