# README.md's measured tables, row by row (the fields: bench/model_cards.py). The one run of its recipe: no row
# was picked on, so none is held out.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 65.6, hurdle: 50.0, parkour: 40.6, step: 90.6}
    picked: false
    measured: 64b8155, 2026-12-24
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 100.0, gap: 71.9, hurdle: 46.9, parkour: 62.5, step: 81.2}
    picked: false
    measured: 64b8155, 2026-12-24
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 96.9, gap: 65.6, hurdle: 71.9, parkour: 59.4, step: 90.6}
    picked: false
    measured: 64b8155, 2026-12-24
  - label: this student, overexposed, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt, lighting=overexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 0.0, hurdle: 12.5, parkour: 37.5, step: 78.1}
    picked: false
    measured: 64b8155, 2026-12-24
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 21.9, hurdle: 6.2, parkour: 34.4, step: 59.4}
    picked: false
    measured: 64b8155, 2026-12-24
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/depth_ann/model.pt, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 56.2, hurdle: 12.5, parkour: 56.2, step: 62.5}
    picked: false
    measured: 64b8155, 2026-12-24
