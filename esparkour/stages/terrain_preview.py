"""``esparkour terrain-preview``: write ``terrain.png`` and ``terrain.json`` (sampled obstacle sizes) to the run dir."""

from __future__ import annotations

import json

from omegaconf import DictConfig, OmegaConf

from esparkour.reports.terrain_map import plot_terrain
from esparkour.stages.checks import check_inputs
from esparkour.stages.common import run_dir
from esparkour.world.terrain import generate_terrain


def run(cfg: DictConfig) -> None:
    check_inputs("terrain-preview", cfg)
    layout = generate_terrain(OmegaConf.to_object(cfg.terrain))
    out = run_dir()
    plot_terrain(layout, out / "terrain.png")
    (out / "terrain.json").write_text(json.dumps(layout.features, indent=1))
    print(
        f"[terrain-preview] {layout.num_levels} levels x {layout.num_cols} columns, {len(layout.boxes.roll)} boxes: "
        f"{out / 'terrain.png'}"
    )
