# README.md's measured tables, row by row (the fields: bench/model_cards.py). This DAgger (seed 2) was picked over its
# seed 3 on the validation terrain, seed 4000 (64 episodes a type on 8 tracks: 386 points against 342), so no row here
# took part in the pick. The teacher's rows are as its own card measured them.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 93.8, gap: 84.4, hurdle: 65.6, parkour: 56.2, step: 68.8}
    picked: false
    measured: d4c51bf, 2026-12-24
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 93.8, gap: 75.0, hurdle: 62.5, parkour: 56.2, step: 75.0}
    picked: false
    measured: d4c51bf, 2026-12-24
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 93.8, gap: 71.9, hurdle: 84.4, parkour: 75.0, step: 78.1}
    picked: false
    measured: d4c51bf, 2026-12-24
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
    figures: {flat: 93.8, gap: 59.4, hurdle: 68.8, parkour: 65.6, step: 75.0}
    picked: false
    measured: d4c51bf, 2026-12-24
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 90.6, gap: 56.2, hurdle: 9.4, parkour: 50.0, step: 31.2}
    picked: false
    measured: d4c51bf, 2026-12-24
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 81.2, hurdle: 46.9, parkour: 46.9, step: 68.8}
    picked: false
    measured: d4c51bf, 2026-12-24
