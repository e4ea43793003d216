"""Parkour terrain generator: a grid of box-built sub-terrains and its analytic height map.

Rows are difficulty levels on the paper's 10-level scale (d = row / 9), columns are terrain types,
as in Extreme Parkour's ``terrain.py``. A grid of fewer levels holds the easiest ones, so "level 3"
means the same obstacles whatever the grid size. Every obstacle is a MuJoCo box, so gaps, steps, hurdles and stones are
exact and cheap to collide with and ray-cast; the height map is rasterised from the same boxes, so
scandots, goals and measurements agree with the geometry by construction.

A sub-terrain spans ``length`` metres along +x (the running direction) and ``width`` metres along y.
Its walking surface is at z = 0; pits drop below it. Level ``r`` occupies x in [r L, (r+1) L] and
column ``c`` occupies y in [c W, (c+1) W].
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from esparkour.world.config import DIFFICULTY_LEVELS, TerrainConfig

FLOOR_Z = -1.0  # everything sits on a floor plane here; pits reach down to at most this depth


@dataclass
class Boxes:
    """Axis-aligned boxes, optionally rolled about x (inclined stones), in world coordinates."""

    center: np.ndarray  # (M, 3)
    half: np.ndarray  # (M, 3)
    roll: np.ndarray  # (M,) rotation about x (rad)
    rough: np.ndarray  # (M,) roughness offset of the top (m); 0 for obstacles

    @staticmethod
    def concat(parts: list["Boxes"]) -> "Boxes":
        return Boxes(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("center", "half", "roll", "rough")))


@dataclass
class HeightMap:
    """Top-surface height on a regular grid: heights[i, j] is the height at x0 + i*res, y0 + j*res."""

    heights: np.ndarray  # (H, W) float32
    edges: np.ndarray  # (H, W) bool: cells on an obstacle edge (ignoring roughness)
    origin: np.ndarray  # (2,) world xy of cell (0, 0)
    resolution: float

    def __post_init__(self) -> None:
        # A one-cell floor border lets lookups clip indices instead of masking points off the map.
        self._padded = np.pad(self.heights, 1, constant_values=FLOOR_Z)
        self._padded_edges = np.pad(self.edges, 1, constant_values=False)
        self._limit = np.array(self._padded.shape) - 1

    def cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices into the padded maps of the cells nearest to world points (x, y)."""
        inv = 1.0 / self.resolution
        i = ((x - self.origin[0]) * inv + 1.5).astype(np.intp)  # +1 border cell, +0.5 rounding
        j = ((y - self.origin[1]) * inv + 1.5).astype(np.intp)
        np.clip(i, 0, self._limit[0], out=i)
        np.clip(j, 0, self._limit[1], out=j)
        return i, j

    def height(self, xy: np.ndarray) -> np.ndarray:
        """Nearest-cell height at world points ``xy`` (..., 2); the floor outside the map."""
        return self._padded[self.cells(xy[..., 0], xy[..., 1])]

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self._padded[self.cells(x, y)]

    def on_edge(self, xy: np.ndarray) -> np.ndarray:
        return self._padded_edges[self.cells(xy[..., 0], xy[..., 1])]

    def height_around(self, base_xy: np.ndarray, yaw: np.ndarray, pattern: np.ndarray) -> np.ndarray:
        """Heights (N, K) at a pattern of points (K, 2) given in each robot's yaw-aligned frame."""
        return _heights_around(self._padded, self.origin, 1.0 / self.resolution, base_xy, yaw, pattern)


@numba.njit(cache=True, fastmath=True)
def _heights_around(padded, origin, inv_res, base_xy, yaw, pattern):
    """One pass per robot: rotate the pattern by its yaw, shift to its position, read the nearest cell."""
    n, k = base_xy.shape[0], pattern.shape[0]
    hmax, wmax = padded.shape[0] - 1, padded.shape[1] - 1
    out = np.empty((n, k), dtype=np.float32)
    for e in range(n):
        c, s = np.cos(yaw[e]), np.sin(yaw[e])
        for p in range(k):
            x = base_xy[e, 0] + c * pattern[p, 0] - s * pattern[p, 1]
            y = base_xy[e, 1] + s * pattern[p, 0] + c * pattern[p, 1]
            i = min(max(int((x - origin[0]) * inv_res + 1.5), 0), hmax)
            j = min(max(int((y - origin[1]) * inv_res + 1.5), 0), wmax)
            out[e, p] = padded[i, j]
    return out


@dataclass
class TerrainLayout:
    """Everything the world and the env need to know about a generated terrain."""

    config: TerrainConfig
    boxes: Boxes
    heightmap: HeightMap
    types: list[str]  # type of each column
    origins: np.ndarray  # (levels, cols, 3) spawn point of each sub-terrain (start platform centre)
    goals: np.ndarray  # (levels, cols, num_goals, 3)
    features: list[dict]  # per sub-terrain: level, column, type and the sampled obstacle sizes

    @property
    def num_levels(self) -> int:
        return self.origins.shape[0]

    @property
    def num_cols(self) -> int:
        return self.origins.shape[1]


def lerp(pair: list[float], d: float) -> float:
    return float(pair[0] + (pair[1] - pair[0]) * d)


class _Track:
    """Builds one sub-terrain in local coordinates (x along the track, y across it, ground z = 0)."""

    def __init__(self, cfg: TerrainConfig, d: float, rng: np.random.Generator):
        self.cfg, self.d, self.rng = cfg, d, rng
        self.boxes: list[tuple[float, float, float, float, float, float, float, float]] = []
        self.goals: list[tuple[float, float, float]] = []
        self.rough = lerp(cfg.roughness, d)

    def box(
        self, x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, roll: float = 0.0, rough: float = 0.0
    ) -> None:
        if x1 - x0 > 1e-6 and y1 - y0 > 1e-6:
            self.boxes.append((x0, x1, y0, y1, z0, z1, roll, rough))

    def ground(self, x0: float, x1: float, top: float = 0.0) -> None:
        """A full-width walking surface from x0 to x1, tiled with roughness."""
        if self.rough <= 0.0:
            self.box(x0, x1, 0.0, self.cfg.width, FLOOR_Z, top)
            return
        tile = self.cfg.roughness_tile
        xs = np.linspace(x0, x1, max(1, int(round((x1 - x0) / tile))) + 1)
        ys = np.linspace(0.0, self.cfg.width, max(1, int(round(self.cfg.width / tile))) + 1)
        for xa, xb in zip(xs[:-1], xs[1:]):
            for ya, yb in zip(ys[:-1], ys[1:]):
                offset = float(self.rng.uniform(-self.rough, self.rough))
                self.box(xa, xb, ya, yb, FLOOR_Z, top + offset, rough=offset)

    def pit(self, x0: float, x1: float, depth: float) -> None:
        self.box(x0, x1, 0.0, self.cfg.width, FLOOR_Z, -depth)

    def lengths(self, n: int, lo: float, hi: float, room: float) -> np.ndarray:
        """n uniform draws in [lo, hi], shrunk together if they would not fit in ``room``."""
        draws = self.rng.uniform(lo, hi, n)
        return draws * min(1.0, room / draws.sum())

    def goal(self, x: float, y: float | None = None, z: float = 0.0) -> None:
        self.goals.append((x, self.cfg.width / 2 if y is None else y, z))

    def finish(self, x: float) -> None:
        """Ground to the end of the track; remaining goals spread over it, the last near its end."""
        cfg = self.cfg
        self.ground(x, cfg.length)
        missing = cfg.num_goals - len(self.goals)
        end = cfg.length - 0.5
        for k in range(missing):
            self.goal(x + (end - x) * (k + 1) / missing)


def _build_gap(t: _Track) -> dict:
    cfg, d = t.cfg, t.d
    n = cfg.num_goals - 1
    width = lerp(cfg.gap_width, d)
    depth = float(t.rng.uniform(*cfg.pit_depth))
    room = cfg.length - cfg.start_platform - 1.0 - n * width
    plats = t.lengths(n, *cfg.gap_platform, room)
    t.ground(0.0, cfg.start_platform)
    x = cfg.start_platform
    for plat in plats:
        t.pit(x, x + width, depth)
        x += width
        t.ground(x, x + plat)
        t.goal(x + plat / 2)
        x += plat
    t.finish(x)
    return {"gap_width": width, "pit_depth": depth}


def _build_step(t: _Track) -> dict:
    cfg, d = t.cfg, t.d
    height = lerp(cfg.step_height, d)
    n_blocks = (cfg.num_goals - 1 + 1) // 2
    room = cfg.length - cfg.start_platform - 1.0
    seg = t.lengths(2 * n_blocks, *cfg.step_length, room)
    t.ground(0.0, cfg.start_platform)
    x = cfg.start_platform
    for k in range(n_blocks):
        up, flat = seg[2 * k], seg[2 * k + 1]
        t.box(x, x + up, 0.0, cfg.width, FLOOR_Z, height)
        t.goal(x + up / 2, z=height)
        x += up
        t.ground(x, x + flat)
        if len(t.goals) < cfg.num_goals - 1:
            t.goal(x + flat / 2)
        x += flat
    t.finish(x)
    return {"step_height": height}


def _build_hurdle(t: _Track) -> dict:
    cfg, d = t.cfg, t.d
    n = cfg.num_goals - 1
    thickness = lerp(cfg.hurdle_thickness, d)
    room = cfg.length - cfg.start_platform - 1.0
    spacing = t.lengths(n, *cfg.hurdle_spacing, room)
    heights = t.rng.uniform(lerp(cfg.hurdle_height_lo, d), lerp(cfg.hurdle_height_hi, d), n)
    t.ground(0.0, cfg.length)
    x = cfg.start_platform
    for gap, h in zip(spacing, heights):
        hx = x + gap / 2 - thickness / 2
        t.box(hx, hx + thickness, 0.0, cfg.width, 0.0, float(h))
        t.goal(x + gap - 0.1)
        x += gap
    t.goals.append((cfg.length - 0.5, cfg.width / 2, 0.0))
    return {"hurdle_heights": heights.tolist(), "hurdle_thickness": thickness}


def _build_parkour(t: _Track) -> dict:
    cfg, d = t.cfg, t.d
    n = cfg.num_goals - 1
    depth = float(t.rng.uniform(*cfg.pit_depth))
    incline = lerp(cfg.stone_incline, d)
    lengths = t.rng.uniform(lerp(cfg.stone_length_lo, d), lerp(cfg.stone_length_hi, d), n)
    gaps = t.rng.uniform(lerp(cfg.stone_gap_lo, d), lerp(cfg.stone_gap_hi, d), n)
    offsets = t.rng.uniform(lerp(cfg.stone_y_lo, d), lerp(cfg.stone_y_hi, d), n) * np.where(
        np.arange(n) % 2 == 0, 1.0, -1.0
    )
    room = cfg.length - cfg.start_platform - 1.0
    scale = min(1.0, room / float(np.sum(lengths + np.maximum(gaps, 0.0))))
    lengths, gaps = lengths * scale, gaps * scale
    t.ground(0.0, cfg.start_platform)
    x = cfg.start_platform
    end = cfg.start_platform + float(np.sum(lengths + gaps)) + max(0.0, float(gaps[0]))
    t.pit(x, end, depth)
    roll = float(np.arctan2(incline, cfg.stone_width))
    x += max(0.0, float(gaps[0]))
    for k in range(n):
        y = cfg.width / 2 + float(offsets[k])
        sign = 1.0 if offsets[k] > 0 else -1.0
        half_w = cfg.stone_width / 2
        t.box(x, x + lengths[k], y - half_w, y + half_w, FLOOR_Z, 0.0, roll=sign * roll)
        t.goal(x + lengths[k] / 2, y)
        x += lengths[k] + gaps[k]
    t.finish(max(x, end))
    return {
        "pit_depth": depth,
        "stone_lengths": lengths.tolist(),
        "stone_gaps": gaps.tolist(),
        "stone_y_offsets": offsets.tolist(),
        "stone_incline": incline,
    }


def _build_flat(t: _Track) -> dict:
    t.ground(0.0, t.cfg.start_platform)
    t.finish(t.cfg.start_platform)
    return {}


BUILDERS = {
    "gap": _build_gap,
    "step": _build_step,
    "hurdle": _build_hurdle,
    "parkour": _build_parkour,
    "flat": _build_flat,
}


def _top_height(x0, x1, y0, y1, z1, roll, ys: np.ndarray) -> np.ndarray:
    """Top surface of a (possibly rolled) box along y: the centre line stays at z1."""
    return z1 + np.tan(roll) * (ys - (y0 + y1) / 2)


def _rasterise(boxes: list[tuple], shape: tuple[int, int], res: float, with_roughness: bool) -> np.ndarray:
    hmap = np.full(shape, FLOOR_Z, dtype=np.float32)
    for x0, x1, y0, y1, _z0, z1, roll, rough in boxes:
        i0, i1 = int(np.ceil(x0 / res - 1e-6)), int(np.floor(x1 / res + 1e-6)) + 1  # cells on a face count as inside
        j0, j1 = int(np.ceil(y0 / res - 1e-6)), int(np.floor(y1 / res + 1e-6)) + 1
        i0, j0 = max(i0, 0), max(j0, 0)
        i1, j1 = min(i1, shape[0]), min(j1, shape[1])
        if i1 <= i0 or j1 <= j0:
            continue
        top = _top_height(x0, x1, y0, y1, z1 if with_roughness else z1 - rough, roll, np.arange(j0, j1) * res)
        hmap[i0:i1, j0:j1] = np.maximum(hmap[i0:i1, j0:j1], top[None, :])
    return hmap


def _edges(smooth: np.ndarray, res: float, step: float = 0.08) -> np.ndarray:
    """Cells within one cell of a height jump larger than ``step`` (gap rims, step and stone edges)."""
    jump = np.zeros_like(smooth, dtype=bool)
    dx = np.abs(np.diff(smooth, axis=0)) > step
    dy = np.abs(np.diff(smooth, axis=1)) > step
    jump[1:] |= dx
    jump[:-1] |= dx
    jump[:, 1:] |= dy
    jump[:, :-1] |= dy
    return jump


def _border_boxes(length: float, width: float, border: float) -> Boxes:
    """Four ground slabs (top z = 0) framing the grid [0, length] x [0, width]."""
    lo = np.array([[-border, -border], [length, -border], [0.0, -border], [0.0, width]])
    hi = np.array([[0.0, width + border], [length + border, width + border], [length, 0.0], [length, width + border]])
    center = np.concatenate([(lo + hi) / 2, np.full((4, 1), FLOOR_Z / 2)], 1)
    half = np.concatenate([(hi - lo) / 2, np.full((4, 1), -FLOOR_Z / 2)], 1)
    return Boxes(center=center, half=half, roll=np.zeros(4), rough=np.zeros(4))


def generate_terrain(cfg: TerrainConfig) -> TerrainLayout:
    """Generate the full grid, deterministic in ``cfg.seed`` (its keys checked by ``TerrainConfig``)."""
    types = [t for t in cfg.types for _ in range(cfg.columns_per_type)]
    rng = np.random.default_rng(cfg.seed)
    n_rows, n_cols = cfg.num_levels, len(types)
    res = cfg.resolution
    local_shape = (int(round(cfg.length / res)) + 1, int(round(cfg.width / res)) + 1)
    pad = int(round(cfg.border / res))
    grid = (n_rows * (local_shape[0] - 1) + 1, n_cols * (local_shape[1] - 1) + 1)
    heights = np.zeros((grid[0] + 2 * pad, grid[1] + 2 * pad), np.float32)  # the border is ground at z = 0
    heights[pad : pad + grid[0], pad : pad + grid[1]] = FLOOR_Z
    edges = np.zeros(heights.shape, bool)
    world_boxes = [_border_boxes(n_rows * cfg.length, n_cols * cfg.width, pad * res)] if pad else []
    origins = np.zeros((n_rows, n_cols, 3))
    goals = np.zeros((n_rows, n_cols, cfg.num_goals, 3))
    features = []
    for r in range(n_rows):
        d = r / (DIFFICULTY_LEVELS - 1)
        for c, kind in enumerate(types):
            track = _Track(cfg, d, rng)
            sizes = BUILDERS[kind](track)
            features.append({"level": r, "column": c, "type": kind, "difficulty": d, **sizes})
            offset = np.array([r * cfg.length, c * cfg.width])
            tile = _rasterise(track.boxes, local_shape, res, with_roughness=True)
            smooth = _rasterise(track.boxes, local_shape, res, with_roughness=False)
            i0, j0 = pad + r * (local_shape[0] - 1), pad + c * (local_shape[1] - 1)
            view = (slice(i0, i0 + local_shape[0]), slice(j0, j0 + local_shape[1]))
            heights[view] = np.maximum(heights[view], tile)
            edges[view] |= _edges(smooth, res)
            b = np.asarray(track.boxes)
            lo = np.stack([b[:, 0] + offset[0], b[:, 2] + offset[1], b[:, 4]], 1)
            hi = np.stack([b[:, 1] + offset[0], b[:, 3] + offset[1], b[:, 5]], 1)
            center, half = (lo + hi) / 2, (hi - lo) / 2
            center[:, 2] = hi[:, 2] - half[:, 2] / np.cos(b[:, 6])  # a rolled box keeps its top centre line at z1
            world_boxes.append(Boxes(center=center, half=half, roll=b[:, 6], rough=b[:, 7]))
            origins[r, c] = (offset[0] + min(1.0, cfg.start_platform / 2), offset[1] + cfg.width / 2, 0.0)
            g = np.asarray(track.goals[: cfg.num_goals])
            goals[r, c] = g + np.array([offset[0], offset[1], 0.0])
    hmap = HeightMap(heights=heights, edges=edges, origin=np.full(2, -pad * res), resolution=res)
    return TerrainLayout(cfg, Boxes.concat(world_boxes), hmap, types, origins, goals, features)
