# The measured table of README.md, row by row: tests/test_model_cards.py holds the README's table to these rows, and
# bench/model_cards.py re-runs each row (esparkour evaluate with its overrides, its terrain seed and its episodes a
# type) and flags each figure that moved by more than two standard errors. Figures are success % per terrain type.
# picked: the model was chosen on these figures' tracks; the bench then re-measures the row on held_out_seed, a terrain
# that took no part in the choice, as well.
rows:
  - label: "**this average (11500-11800)**, 3"
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: "**this average**, 6"
    overrides: [evaluate.level=6]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 62.5, hurdle: 93.8, parkour: 53.1, step: 100.0}
    picked: true
    held_out_seed: 2000
    measured: 1cb86a6, 2026-12-24
  - label: "this average, 3, terrain 2000"
    overrides: [evaluate.level=3]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 90.6, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: "this average, 6, terrain 2000"
    overrides: [evaluate.level=6]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 100.0, gap: 68.8, hurdle: 90.6, parkour: 40.6, step: 93.8}
    picked: false
    measured: 1cb86a6, 2026-12-24
