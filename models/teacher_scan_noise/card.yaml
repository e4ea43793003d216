# README.md's measured table, row by row (the fields: bench/model_cards.py). model.pt is the run's last checkpoint,
# picked on no terrain. student-84dffbb.pt is the own-estimates student, shipped when these were measured.
git_files:
  student-84dffbb.pt: 71f1aba:models/student/event_snn/model.pt
rows:
  - label: this teacher, the true scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 96.9, hurdle: 100.0, parkour: 81.2, step: 96.9}
    picked: false
    measured: 68bc17a, 2026-12-19
  - label: the shipped teacher, the true scandots
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 90.6, step: 100.0}
    picked: false
    measured: d1dff61, 2026-12-15
  - label: this teacher, degraded scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt, env.scan_noise.episode_fraction=1,
                "env.scan_noise.shift_m=[-0.15,0.15]", "env.scan_noise.blur_cells=[0,1.5]",
                "env.scan_noise.gain=[0.3,1.0]", env.scan_noise.std=0.05]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 65.6, hurdle: 31.2, parkour: 68.8, step: 78.1}
    picked: false
    measured: 68bc17a, 2026-12-19
  - label: the shipped teacher, degraded scandots
    overrides: [evaluate.level=3, env.scan_noise.episode_fraction=1, "env.scan_noise.shift_m=[-0.15,0.15]",
                "env.scan_noise.blur_cells=[0,1.5]", "env.scan_noise.gain=[0.3,1.0]", env.scan_noise.std=0.05]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 40.6, hurdle: 6.2, parkour: 43.8, step: 59.4}
    picked: false
    measured: 68bc17a, 2026-12-19
  - label: this teacher, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher_scan_noise/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 50.0, hurdle: 31.2, parkour: 34.4, step: 62.5}
    picked: false
    measured: 68bc17a, 2026-12-19
  - label: the shipped teacher, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 96.9, gap: 28.1, hurdle: 15.6, parkour: 43.8, step: 59.4}
    picked: false
    measured: 68bc17a, 2026-12-19
