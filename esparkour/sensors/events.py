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

import numba
import numpy as np

from esparkour.sensors.config import EventCameraConfig


def log_intensity(cfg: EventCameraConfig, intensity: np.ndarray) -> np.ndarray:
    """Log brightness inside the sensor's dynamic range (clipped at full scale and at its dark floor)."""
    floor = cfg.full_scale * 10 ** (-cfg.dynamic_range_db / 20)
    return np.log(np.clip(intensity, floor, cfg.full_scale) + cfg.log_eps)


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
        n, counts = counts.shape[0], np.ascontiguousarray(counts)  # the events are added through its flat view
        shot = np.broadcast_to(np.asarray(shot_hz, dtype=np.float64), (n,))
        leak = np.broadcast_to(np.asarray(leak_hz, dtype=np.float64), (n,))
        if not (shot > 0).any() and not (leak > 0).any():
            return counts
        dark = log_i < log_i.mean(axis=(1, 2), keepdims=True)
        bright_weight = 1 / (1 + (dark_boost - 1) * dark.mean(axis=(1, 2)))  # the bright pixels' share of shot_hz
        groups = [(_MarkedPixels(m), w) for m, w in ((dark, dark_boost * bright_weight), (~dark, bright_weight))]
        for channel, channel_leak in ((0, leak), (1, np.zeros(n))):
            for pixels, weight in groups:
                self._scatter_poisson(counts, channel, pixels, (shot / 2 * weight + channel_leak) * window_s)
        return counts

    def _scatter_poisson(self, counts: np.ndarray, channel: int, pixels: _MarkedPixels, lam: np.ndarray) -> None:
        """Add per-pixel Poisson counts of mean ``lam[robot]`` on ``pixels`` to ``counts[:, channel]``.

        The same in law as one draw per pixel, at the cost of the events: each robot's Poisson total over its
        marked pixels, scattered uniformly over them."""
        totals = self.rng.poisson(lam * pixels.per_robot)
        robot = np.repeat(np.arange(len(lam)), totals)
        picks = pixels.start[robot] + (self.rng.random(len(robot)) * pixels.per_robot[robot]).astype(np.int64)
        _add_events(counts.reshape(-1), pixels.index[picks], channel, counts[0, 0].size)


@numba.njit(cache=True)
def _add_events(counts, pixels, channel, size):
    """One event at each of ``pixels`` (flat (robot, row, column) indices, ``size`` pixels an image) in channel
    ``channel`` of the flat count frames (N, 2, H, W): a scatter-add at the cost of the events, not of the frame."""
    for p in pixels:
        counts[(p // size) * 2 * size + channel * size + p % size] += 1.0


class _MarkedPixels:
    """The flat indices of the pixels a mask (N, H, W) marks, grouped by robot (the slowest axis), and where each
    robot's run starts: found once a frame for the four draws (two polarities, dark and bright pixels) that share
    them."""

    def __init__(self, mask: np.ndarray):
        self.index = np.flatnonzero(mask)
        self.per_robot = mask.reshape(mask.shape[0], -1).sum(1)
        self.start = np.concatenate([[0], np.cumsum(self.per_robot)[:-1]])


class LinearizedEventModel(_EventModel):
    """dL = -grad(L) . flow * window from a single frame (no state between windows)."""

    def window(self, log_i: np.ndarray, flow: np.ndarray, window_s: float) -> np.ndarray:
        """Count frames (N, 2, H, W) for log brightness (N, H, W) and flow (N, H, W, 2) in px/s."""
        cap = self.max_per_interval(window_s)
        return _linearized_counts(
            np.ascontiguousarray(log_i, dtype=np.float32),
            np.ascontiguousarray(flow, dtype=np.float32),
            np.float32(window_s),
            self.c_pos,
            self.c_neg,
            np.float32(min(cap, np.finfo(np.float32).max)),
        )


@numba.njit(parallel=True, cache=True)
def _linearized_counts(log_i, flow, window_s, c_pos, c_neg, cap):
    """dL = -grad(L) . flow * window and the counts min(floor(|dL| / C), cap) in one pass over the pixels, in float32
    throughout. grad(L) is the central difference along columns and rows, one-sided at the image's borders and zero
    along an axis one pixel long. 3x faster than the same arithmetic on whole arrays (1.7 against 0.6 ms for 32
    robots), whose temporaries it skips."""
    n, h, w = log_i.shape
    counts = np.zeros((n, 2, h, w), dtype=np.float32)
    gx = np.zeros((n, w), dtype=np.float32)
    for e in numba.prange(n):
        row = gx[e]
        for y in range(h):
            line = log_i[e, y]
            if w > 1:
                row[0] = line[1] - line[0]
                for x in range(1, w - 1):
                    row[x] = (line[x + 1] - line[x - 1]) * np.float32(0.5)
                row[w - 1] = line[w - 1] - line[w - 2]
            if h < 2:
                up, down, scale = 0, 0, np.float32(0.0)
            elif y == 0:
                up, down, scale = 1, 0, np.float32(1.0)
            elif y == h - 1:
                up, down, scale = h - 1, h - 2, np.float32(1.0)
            else:
                up, down, scale = y + 1, y - 1, np.float32(0.5)
            for x in range(w):
                gy = (log_i[e, up, x] - log_i[e, down, x]) * scale
                dl = -(row[x] * flow[e, y, x, 0] + gy * flow[e, y, x, 1]) * window_s
                counts[e, 0, y, x] = min(np.floor(max(dl, np.float32(0.0)) / c_pos[e, y, x]), cap)
                counts[e, 1, y, x] = min(np.floor(max(-dl, np.float32(0.0)) / c_neg[e, y, x]), cap)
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
    fires = np.array(
        [[((k + 1) * m) // bins > (k * m) // bins for k in range(bins)] for m in range(bins + 1)], dtype=np.float32
    )  # fires[m, k]: whether bin k holds one of m events (m >= bins fires every bin)
    return _spread_over_bins(np.ascontiguousarray(counts, dtype=np.float32), fires)


@numba.njit(parallel=True, cache=True)
def _spread_over_bins(counts, fires):
    """``time_bins``'s rule by table, one pass over the count frames (2.0 against 0.6 ms for 32 robots at T = 4 with
    whole-array comparisons)."""
    n, channels, h, w = counts.shape
    bins = fires.shape[1]
    out = np.empty((n, bins, channels, h, w), dtype=np.float32)
    for e in numba.prange(n):
        for k in range(bins):
            for c in range(channels):
                for y in range(h):
                    for x in range(w):
                        out[e, k, c, y, x] = fires[min(int(counts[e, c, y, x]), bins), k]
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
