# README.md's measured tables, row by row (the fields: bench/model_cards.py). Seed 2 of this DAgger shipped over seed 3
# on terrains 1000 and 2000 under normal light (700 points against 685), so those rows are picked; terrain 3000 took
# no part. The lighting rows were not compared in the pick.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 93.8, gap: 65.6, hurdle: 53.1, parkour: 53.1, step: 84.4}
    picked: true
    held_out_seed: 3000
    measured: 9bca28c, 2026-12-21
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 90.6, gap: 75.0, hurdle: 62.5, parkour: 37.5, step: 84.4}
    picked: true
    held_out_seed: 3000
    measured: 9bca28c, 2026-12-21
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 96.9, gap: 65.6, hurdle: 75.0, parkour: 62.5, step: 84.4}
    picked: false
    measured: 713966b, 2026-12-21
  - label: its teacher (the shipped teacher), terrain 1000
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 90.6, step: 100.0}
    picked: false
    measured: d1dff61, 2026-12-15
  - label: its teacher, terrain 2000
    overrides: [evaluate.level=3]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 96.9, step: 100.0}
    picked: false
    measured: f517729, 2026-12-18
  - label: this student, overexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=overexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 71.9, hurdle: 68.8, parkour: 50.0, step: 96.9}
    picked: false
    measured: 9bca28c, 2026-12-21
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 84.4, gap: 59.4, hurdle: 28.1, parkour: 21.9, step: 21.9}
    picked: false
    measured: 9bca28c, 2026-12-21
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 71.9, hurdle: 53.1, parkour: 43.8, step: 81.2}
    picked: false
    measured: 9bca28c, 2026-12-21
