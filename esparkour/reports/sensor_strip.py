"""Pictures of what the sensors see: depth and event frames side by side, events red (+) and blue (-)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from esparkour.sensors.event_image import event_rgb  # noqa: E402


def plot_sensor_strip(
    rows: dict[str, tuple[np.ndarray, np.ndarray]], out_png: Path, max_depth: float, title: str
) -> None:
    """rows: condition -> (depth frames (T, H, W), event frames (T, 2, H, W)); one depth and one event row each."""
    names = list(rows)
    cmap = plt.get_cmap("viridis_r").copy()
    cmap.set_bad("black")  # depth holes (0) show black
    frames = rows[names[0]][0].shape[0]
    fig, axes = plt.subplots(
        2 * len(names), frames, figsize=(1.9 * frames + 0.8, 1.45 * 2 * len(names)), squeeze=False, layout="constrained"
    )
    for r, name in enumerate(names):
        depth, events = rows[name]
        for t in range(frames):
            ax_d, ax_e = axes[2 * r, t], axes[2 * r + 1, t]
            depth_image = ax_d.imshow(np.ma.masked_equal(depth[t], 0.0), cmap=cmap, vmin=0.0, vmax=max_depth)
            ax_e.imshow(event_rgb(events[t]))
            for ax in (ax_d, ax_e):
                ax.set_xticks([])
                ax.set_yticks([])
            if t == 0:
                ax_d.set_ylabel(f"{name}\ndepth", fontsize=8)
                ax_e.set_ylabel(f"{name}\nevents", fontsize=8)
            if r == 0:
                ax_d.set_title(f"t = {t * 0.1:.1f} s", fontsize=8)
    fig.colorbar(
        depth_image, ax=axes[0::2, :].ravel().tolist(), shrink=0.8, aspect=30, label="depth (m) of the depth rows"
    )
    fig.suptitle(
        f"{title}\ndepth 0-{max_depth:g} m (near yellow, far blue, holes black); events red +, blue -", fontsize=9
    )
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
