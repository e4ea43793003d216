"""A terrain memory the robot carries with it: what the camera saw, moved by odometry (not learned).

The teacher leans hardest on the scandots under and just ahead of its feet (x = -0.3 to 0.45 m), and those
are never in the camera's view (``sensors.camera.ground_in_view``): the bottom image row meets the ground
0.54 m ahead. A GRU left to carry them from earlier frames did not (their estimates correlated no better
with the truth than a guess from the terrain type). This memory carries them geometrically, as an
elevation map does on a real robot:

* at every camera frame the student's estimates of the scandots in view are stored as points
  (position in the yaw-aligned base frame, scandot value);
* every policy step the points move against the robot's motion: the odometry's displacement, the
  heading's turn, and the base's rise (a scandot is z_base - offset - ground, so it grows as the base rises);
* the scandot estimate is, per scandot, a Gaussian-weighted mean of the stored points nearest to it (each
  point counts for the scandot whose grid cell it lies in), with the network's own estimate as a prior of
  weight ``prior`` (what fills places never seen, as after a reset). Splatting each point into its cell
  costs O(points), not O(points x scandots): the kernel is narrower than the scandots' spacing, so a point
  adds next to nothing to any other scandot.

With the student's scandot answers (``student.scan_raised_class``), each point also keeps the answer it was stored under
(0: ground, 1: raised), and with ``answer_share`` > 0 a cell that at least that share of its stored weight answers
alike (raised) reads the mean of those points alone. Why: a bar's views place it a row either side, so
the plain mean of a cell on the bar mixes raised and ground views and reads the bar at a fraction of its height (the
session-31 student's 0.19 m bars peak at 0.11-0.12 m out of view); the views that agree it is raised keep its height.

The points are a ring of the last ``frames`` frames (the oldest dropped first). With ``decay`` < 1 a point's weight
shrinks by that factor at every new frame: the odometry's error grows with the distance moved since a point was
stored, so recent points are the better placed. Everything is batched over
robots; the estimate is differentiable in the stored values, so a loss on it reaches the frames that wrote them.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

KEYS = (
    "memory_points",
    "memory_values",
    "memory_weight",
    "memory_answer",
)  # its entries in the student's recurrent state


@dataclass(frozen=True)
class ScanGrid:
    """The scandots' regular grid in the yaw-aligned base frame, x-major (as ``envs.observations.scandot_pattern``)."""

    x0: float
    dx: float
    nx: int
    y0: float
    dy: float
    ny: int

    @classmethod
    def of(cls, points: torch.Tensor) -> "ScanGrid":
        xs, ys = torch.unique(points[:, 0]), torch.unique(points[:, 1])
        grid = cls(
            float(xs[0]),
            float(xs[1] - xs[0]) if len(xs) > 1 else 1.0,
            len(xs),
            float(ys[0]),
            float(ys[1] - ys[0]) if len(ys) > 1 else 1.0,
            len(ys),
        )
        if len(xs) * len(ys) != len(points) or not torch.allclose(grid.points(), points, atol=1e-5):
            raise ValueError(
                "the scan memory needs the scandots on a regular x-major grid (observations.scandot_x / scandot_y)"
            )
        return grid

    def points(self) -> torch.Tensor:
        xs = self.x0 + self.dx * torch.arange(self.nx, dtype=torch.float32)
        ys = self.y0 + self.dy * torch.arange(self.ny, dtype=torch.float32)
        return torch.stack(torch.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)


def initial_memory(batch: int, points_per_frame: int, frames: int) -> dict[str, torch.Tensor]:
    size = points_per_frame * frames
    return {
        "memory_points": torch.zeros(batch, size, 2),
        "memory_values": torch.zeros(batch, size),
        "memory_weight": torch.zeros(batch, size),  # 0: an empty slot, 1: a stored point
        "memory_answer": torch.zeros(batch, size),
    }  # the answer each point was stored under (0: ground)


def write(
    memory: dict, points: torch.Tensor, values: torch.Tensor, decay: float = 1.0, answers: torch.Tensor | None = None
) -> dict:
    """Store one frame: ``points`` (V, 2) where the in-view scandots lie now, ``values`` (B, V) their estimates, each
    stored under ``answers`` (B, V; None: all ground). The points already stored keep ``decay`` of their weight, so a
    point ``k`` frames old weighs ``decay ** k``."""
    b, v = values.shape
    weight = torch.ones(b, v)
    answer = torch.zeros(b, v) if answers is None else answers.float()
    return {
        "memory_points": torch.cat([points.expand(b, v, 2), memory["memory_points"][:, :-v]], 1),
        "memory_values": torch.cat([values, memory["memory_values"][:, :-v]], 1),
        "memory_weight": torch.cat([weight, decay * memory["memory_weight"][:, :-v]], 1),
        "memory_answer": torch.cat([answer, memory["memory_answer"][:, :-v]], 1),
    }


def move(memory: dict, displacement: torch.Tensor, turn: torch.Tensor) -> dict:
    """The robot moved by ``displacement`` (B, 3: forward, left, up, in its yaw-aligned frame) and turned by ``turn``
    (B,) radians: every stored point moves the other way, and its scandot value grows by the rise."""
    c, s = torch.cos(turn)[:, None], torch.sin(turn)[:, None]
    p = memory["memory_points"] - displacement[:, None, :2]
    rotated = torch.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], -1)
    return {**memory, "memory_points": rotated, "memory_values": memory["memory_values"] + displacement[:, 2:3]}


def read(
    memory: dict, grid: ScanGrid, prior: torch.Tensor, radius: float, prior_weight: float, answer_share: float = 0.0
) -> torch.Tensor:
    """Estimates (B, K) at the grid's scandots: each stored value weighted by exp(-d^2 / 2 radius^2) at the scandot of
    its cell, and ``prior`` (B, K) with weight ``prior_weight``. With ``answer_share`` > 0, a cell where the points
    stored under the raised answer hold at least that share of its stored weight reads their weighted mean alone."""
    p = memory["memory_points"]
    ix, iy = torch.round((p[..., 0] - grid.x0) / grid.dx), torch.round((p[..., 1] - grid.y0) / grid.dy)
    inside = (ix >= 0) & (ix < grid.nx) & (iy >= 0) & (iy < grid.ny)
    ix, iy = ix.clamp(0, grid.nx - 1), iy.clamp(0, grid.ny - 1)
    d2 = (p[..., 0] - (grid.x0 + grid.dx * ix)) ** 2 + (p[..., 1] - (grid.y0 + grid.dy * iy)) ** 2
    w = torch.exp(-d2 / (2 * radius**2)) * memory["memory_weight"] * inside
    cell = (ix * grid.ny + iy).long()

    def cell_sum(x: torch.Tensor) -> torch.Tensor:
        return torch.zeros_like(prior).scatter_add(1, cell, x)

    stored = cell_sum(w)
    estimate = (cell_sum(w * memory["memory_values"]) + prior_weight * prior) / (stored + prior_weight)
    if answer_share <= 0:
        return estimate
    raised = w * (memory["memory_answer"] == 1)
    weight = cell_sum(raised)
    agree = weight / stored.clamp_min(1e-12) >= answer_share
    return torch.where(agree, cell_sum(raised * memory["memory_values"]) / weight.clamp_min(1e-12), estimate)
