"""Top-down picture of a generated terrain grid: height map in metres, goals, levels and types labelled.

Pits are drawn in one colour: their depths (0.2-1.0 m, drawn per track) are no obstacle property a reader compares
across the map, and on a colour scale they speckled the picture like noise."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from esparkour.world.config import DIFFICULTY_LEVELS
from esparkour.world.terrain import TerrainLayout

PIT_BELOW = -0.1  # m: lower than any walking surface (roughness tiles stay within a few cm of 0), so only pits
PIT_COLOUR = "#243a73"


def plot_terrain(layout: TerrainLayout, out_png: Path, title: str = "") -> None:
    cfg, hm = layout.config, layout.heightmap
    h, w = hm.heights.shape
    extent = (
        hm.origin[0],
        hm.origin[0] + (h - 1) * hm.resolution,
        hm.origin[1],
        hm.origin[1] + (w - 1) * hm.resolution,
    )
    fig_w = max(8.0, min(40.0, (extent[1] - extent[0]) / 4))
    fig, ax = plt.subplots(figsize=(fig_w, max(3.0, fig_w * (extent[3] - extent[2]) / (extent[1] - extent[0]) + 1.5)))
    cmap = plt.get_cmap("YlOrBr").copy()
    cmap.set_under(PIT_COLOUR)  # every height below vmin: the pits
    im = ax.imshow(
        hm.heights.T, origin="lower", extent=extent, cmap=cmap, vmin=PIT_BELOW, vmax=0.5, interpolation="nearest"
    )
    goals = layout.goals.reshape(-1, 3)
    ax.scatter(goals[:, 0], goals[:, 1], s=6, c="red", marker="x", label="goals")
    origins = layout.origins.reshape(-1, 3)
    ax.scatter(origins[:, 0], origins[:, 1], s=12, c="black", marker="o", label="spawn")
    ax.set_xticks(
        [(r + 0.5) * cfg.length for r in range(layout.num_levels)],
        [f"level {r}\nd={r / (DIFFICULTY_LEVELS - 1):.2f}" for r in range(layout.num_levels)],
        fontsize=8,
    )
    ax.set_yticks([(c + 0.5) * cfg.width for c in range(layout.num_cols)], layout.types, fontsize=9)
    for r in range(1, layout.num_levels):
        ax.axvline(r * cfg.length, color="white", lw=0.5)
    for c in range(1, layout.num_cols):
        ax.axhline(c * cfg.width, color="white", lw=0.5)
    top, right = ax.secondary_xaxis("top"), ax.secondary_yaxis("right")  # the same data, in metres
    top.set_xlabel("x (m)", fontsize=8)
    right.set_ylabel("y (m)", fontsize=8)
    for axis in (top, right):
        axis.tick_params(labelsize=7)
    ax.set_title(title or f"terrain seed {cfg.seed}: height (m), running direction +x")
    fig.colorbar(
        im,
        ax=ax,
        fraction=0.02,
        pad=0.7 / fig_w,
        extend="min",  # 0.7 inch for the metre axis beside it
        label=f"height (m); pits (below {PIT_BELOW} m) in blue",
    )
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=[*handles, Patch(color=PIT_COLOUR, label="pit")], loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
