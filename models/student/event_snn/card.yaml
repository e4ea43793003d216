# README.md's measured tables, row by row (the fields: bench/model_cards.py). Seed 2 of this DAgger shipped over seed 3
# on terrains 1000 and 2000 under normal light (700 points against 685), so those rows are picked; terrain 3000 took
# no part. The lighting rows were not compared in the pick.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 93.8, gap: 81.2, hurdle: 59.4, parkour: 37.5, step: 84.4}
    picked: true
    held_out_seed: 3000
    measured: 1cb86a6, 2026-12-24
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 93.8, gap: 87.5, hurdle: 56.2, parkour: 75.0, step: 96.9}
    picked: true
    held_out_seed: 3000
    measured: 1cb86a6, 2026-12-24
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 96.9, gap: 68.8, hurdle: 65.6, parkour: 53.1, step: 90.6}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: its teacher (the shipped teacher), terrain 1000
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: its teacher, terrain 2000
    overrides: [evaluate.level=3]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 90.6, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this student, overexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=overexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 78.1, hurdle: 56.2, parkour: 56.2, step: 75.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 84.4, gap: 59.4, hurdle: 9.4, parkour: 40.6, step: 18.8}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 71.9, hurdle: 46.9, parkour: 50.0, step: 71.9}
    picked: false
    measured: 1cb86a6, 2026-12-24
