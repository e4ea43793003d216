# README.md's measured tables, row by row (the fields: bench/model_cards.py). This DAgger (seed 2) was picked over its
# seed 3, and its memory keys (distill.model_memory) over the defaults, on the validation terrain, seed 4000 (64
# episodes a type on 8 tracks: 422 points against 386 and 342), so no row here took part in a pick. The teacher's rows
# are as its own card measured them.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 93.8, gap: 81.2, hurdle: 75.0, parkour: 59.4, step: 93.8}
    picked: false
    measured: 9251795, 2026-12-24
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 90.6, gap: 65.6, hurdle: 75.0, parkour: 56.2, step: 93.8}
    picked: false
    measured: 9251795, 2026-12-24
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 90.6, gap: 90.6, hurdle: 84.4, parkour: 75.0, step: 96.9}
    picked: false
    measured: 9251795, 2026-12-24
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
    figures: {flat: 87.5, gap: 71.9, hurdle: 65.6, parkour: 53.1, step: 87.5}
    picked: false
    measured: 9251795, 2026-12-24
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 93.8, gap: 71.9, hurdle: 18.8, parkour: 53.1, step: 43.8}
    picked: false
    measured: 9251795, 2026-12-24
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 75.0, hurdle: 56.2, parkour: 56.2, step: 81.2}
    picked: false
    measured: 9251795, 2026-12-24
