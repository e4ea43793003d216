"""Terrain features measured on the height map match their configured sizes; generation is seeded."""

import numpy as np
import pytest

from esparkour.world.config import TerrainConfig
from esparkour.world.terrain import generate_terrain, lerp


def _centre_profile(layout, level, col):
    """Heights along the centre line of one sub-terrain, and their x positions (local)."""
    cfg, hm = layout.config, layout.heightmap
    xs = np.arange(0.0, cfg.length, hm.resolution / 2)
    y = layout.origins[level, col, 1]
    pts = np.stack([xs + level * cfg.length, np.full_like(xs, y)], 1)
    return xs, hm.height(pts)


def _runs(mask, xs):
    """Lengths of consecutive True runs."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [xs[min(e, len(xs) - 1)] - xs[s] for s, e in zip(starts, ends)]


@pytest.mark.parametrize("level", [0, 4, 9])
def test_gap_width_and_pit_depth(level):
    layout = generate_terrain(TerrainConfig(types=["gap"]))
    xs, h = _centre_profile(layout, level, 0)
    feat = layout.features[level]
    widths = _runs(h < -0.1, xs)
    assert len(widths) == 7
    assert np.allclose(widths, lerp(layout.config.gap_width, level / 9), atol=1.5 * layout.heightmap.resolution)
    assert h.min() == pytest.approx(-feat["pit_depth"], abs=1e-5)


@pytest.mark.parametrize("level", [0, 5, 9])
def test_step_height(level):
    layout = generate_terrain(TerrainConfig(types=["step"]))
    _, h = _centre_profile(layout, level, 0)
    assert h.max() == pytest.approx(lerp(layout.config.step_height, level / 9), abs=1e-5)
    assert h.min() == pytest.approx(0.0, abs=1e-5)


@pytest.mark.parametrize("level", [0, 9])
def test_hurdle_heights_and_thickness(level):
    layout = generate_terrain(TerrainConfig(types=["hurdle"]))
    xs, h = _centre_profile(layout, level, 0)
    feat = layout.features[level]
    cfg, d = layout.config, level / 9
    assert all(lerp(cfg.hurdle_height_lo, d) <= x <= lerp(cfg.hurdle_height_hi, d) for x in feat["hurdle_heights"])
    thick = _runs(h > 0.05, xs)
    assert len(thick) == 7 and np.allclose(thick, feat["hurdle_thickness"], atol=1.5 * layout.heightmap.resolution)
    assert h.max() == pytest.approx(max(feat["hurdle_heights"]), abs=1e-5)


def test_parkour_stones_alternate_sides_over_a_pit():
    layout = generate_terrain(TerrainConfig(types=["parkour"]))
    feat = layout.features[9]
    offsets = np.array(feat["stone_y_offsets"])
    assert np.all(np.sign(offsets[::2]) > 0) and np.all(np.sign(offsets[1::2]) < 0)
    goals = layout.goals[9, 0]
    y_centre = layout.origins[9, 0, 1]
    assert np.allclose(goals[:7, 1] - y_centre, offsets)
    # the stone top under each goal is walkable ground; beside the stones lies the pit
    assert np.all(layout.heightmap.height(goals[:7, :2]) > -0.05)
    beside = goals[:7, :2] - np.stack([np.zeros(7), np.sign(offsets) * 1.2], 1)
    assert np.all(layout.heightmap.height(beside) < -0.15)


def test_every_track_has_eight_goals_in_order():
    layout = generate_terrain(TerrainConfig())
    g = layout.goals
    assert g.shape[2] == 8
    assert np.all(np.diff(g[..., 0], axis=2) > 0), "goals must advance along the track"


def test_same_seed_same_terrain_other_seed_differs():
    a, b = generate_terrain(TerrainConfig(seed=3)), generate_terrain(TerrainConfig(seed=3))
    c = generate_terrain(TerrainConfig(seed=4))
    assert np.array_equal(a.heightmap.heights, b.heightmap.heights) and np.array_equal(a.boxes.center, b.boxes.center)
    assert not np.array_equal(a.heightmap.heights, c.heightmap.heights)


def test_roughness_offsets_tiles_within_bounds():
    layout = generate_terrain(TerrainConfig(types=["flat"], roughness=[0.02, 0.06]))
    rough = layout.boxes.rough
    assert np.abs(rough).max() <= 0.06 + 1e-9 and np.abs(rough).max() > 0.03


def test_unknown_type_is_refused():
    with pytest.raises(ValueError, match="unknown terrain type"):
        generate_terrain(TerrainConfig(types=["lava"]))


def test_a_smaller_grid_keeps_the_easiest_levels_of_the_ten_level_scale():
    small, full = (
        generate_terrain(TerrainConfig(types=["step"], num_levels=4)),
        generate_terrain(TerrainConfig(types=["step"])),
    )
    # level 3 is d = 3/9 in both: a step of 0.1 + 0.35 * 3/9 m, not the hardest step
    assert [f["difficulty"] for f in small.features] == pytest.approx([f["difficulty"] for f in full.features[:4]])
    assert small.features[3]["difficulty"] == pytest.approx(1 / 3)
    with pytest.raises(ValueError, match="num_levels=11"):
        generate_terrain(TerrainConfig(num_levels=11))
