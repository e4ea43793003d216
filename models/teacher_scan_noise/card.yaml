# README.md's measured table, row by row (the fields: bench/model_cards.py). model.pt is the run's last checkpoint,
# picked on no terrain. student-84dffbb.pt is the own-estimates student, shipped when these were measured.
git_files:
  student-84dffbb.pt: 71f1aba:models/student/event_snn/model.pt
rows:
  - label: this teacher, the true scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 84.4, step: 96.9}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: the shipped teacher, the true scandots
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this teacher, degraded scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt, env.scan_noise.episode_fraction=1,
                "env.scan_noise.shift_m=[-0.15,0.15]", "env.scan_noise.blur_cells=[0,1.5]",
                "env.scan_noise.gain=[0.3,1.0]", env.scan_noise.std=0.05]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 71.9, hurdle: 18.8, parkour: 81.2, step: 71.9}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: the shipped teacher, degraded scandots
    overrides: [evaluate.level=3, env.scan_noise.episode_fraction=1, "env.scan_noise.shift_m=[-0.15,0.15]",
                "env.scan_noise.blur_cells=[0,1.5]", "env.scan_noise.gain=[0.3,1.0]", env.scan_noise.std=0.05]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 37.5, hurdle: 9.4, parkour: 37.5, step: 56.2}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this teacher, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher_scan_noise/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 40.6, hurdle: 12.5, parkour: 31.2, step: 50.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: the shipped teacher, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 40.6, hurdle: 18.8, parkour: 40.6, step: 56.2}
    picked: false
    measured: 1cb86a6, 2026-12-24
