"""Top-down picture of a generated terrain grid: height map, goals, levels and types labelled."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from esparkour.world.terrain import TerrainLayout  # noqa: E402


def plot_terrain(layout: TerrainLayout, out_png: Path, title: str = "") -> None:
    cfg, hm = layout.config, layout.heightmap
    h, w = hm.heights.shape
    extent = (hm.origin[0], hm.origin[0] + (h - 1) * hm.resolution, hm.origin[1], hm.origin[1] + (w - 1) * hm.resolution)
    fig_w = max(8.0, min(40.0, (extent[1] - extent[0]) / 4))
    fig, ax = plt.subplots(figsize=(fig_w, max(3.0, fig_w * (extent[3] - extent[2]) / (extent[1] - extent[0]) + 1.5)))
    im = ax.imshow(hm.heights.T, origin="lower", extent=extent, cmap="terrain", vmin=-1.0, vmax=0.5, interpolation="nearest")
    goals = layout.goals.reshape(-1, 3)
    ax.scatter(goals[:, 0], goals[:, 1], s=6, c="red", marker="x", label="goals")
    origins = layout.origins.reshape(-1, 3)
    ax.scatter(origins[:, 0], origins[:, 1], s=12, c="black", marker="o", label="spawn")
    ax.set_xticks([(r + 0.5) * cfg.length for r in range(layout.num_levels)],
                  [f"level {r}\nd={r / max(1, layout.num_levels - 1):.2f}" for r in range(layout.num_levels)], fontsize=8)
    ax.set_yticks([(c + 0.5) * cfg.width for c in range(layout.num_cols)], layout.types, fontsize=9)
    for r in range(1, layout.num_levels):
        ax.axvline(r * cfg.length, color="white", lw=0.5)
    for c in range(1, layout.num_cols):
        ax.axhline(c * cfg.width, color="white", lw=0.5)
    ax.set_title(title or f"terrain seed {cfg.seed}: height (m), running direction +x")
    fig.colorbar(im, ax=ax, fraction=0.02, pad=0.01, label="height (m)")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
