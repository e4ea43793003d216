# README.md's measured tables, row by row (the fields: bench/model_cards.py). The one run of its recipe: no row
# was picked on, so none is held out.
rows:
  - label: this student, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 90.6, gap: 46.9, hurdle: 25.0, parkour: 46.9, step: 68.8}
    picked: false
    measured: cad3d64, 2026-12-24
  - label: this student, terrain 2000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt]
    terrain_seed: 2000
    episodes: 32
    figures: {flat: 84.4, gap: 50.0, hurdle: 6.2, parkour: 37.5, step: 81.2}
    picked: false
    measured: cad3d64, 2026-12-24
  - label: this student, terrain 3000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt]
    terrain_seed: 3000
    episodes: 32
    figures: {flat: 84.4, gap: 56.2, hurdle: 28.1, parkour: 53.1, step: 65.6}
    picked: false
    measured: cad3d64, 2026-12-24
  - label: this student, overexposed, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt, lighting=overexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 87.5, gap: 56.2, hurdle: 6.2, parkour: 59.4, step: 62.5}
    picked: false
    measured: cad3d64, 2026-12-24
  - label: this student, underexposed, terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt, lighting=underexposed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 87.5, gap: 18.8, hurdle: 6.2, parkour: 31.2, step: 25.0}
    picked: false
    measured: cad3d64, 2026-12-24
  - label: this student, high_speed (1.5 m/s), terrain 1000
    overrides: [evaluate.policy=student, checkpoint=models/student/event_ann/model.pt, lighting=high_speed]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 43.8, hurdle: 6.2, parkour: 59.4, step: 62.5}
    picked: false
    measured: cad3d64, 2026-12-24
