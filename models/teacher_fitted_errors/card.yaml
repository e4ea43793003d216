# README.md's measured table, row by row (the fields: bench/model_cards.py). model.pt stayed at iteration 12759 when
# 12440 and 13239 scored less on terrain 1000's true scandots and student estimates, so those two rows are picked.
# student-84dffbb.pt is the own-estimates student, whose errors the model was fitted to.
git_files:
  student-84dffbb.pt: 71f1aba:models/student/event_snn/model.pt
rows:
  - label: this teacher, the true scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_fitted_errors/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 87.5, parkour: 90.6, step: 96.9}
    picked: true
    held_out_seed: 2000
    measured: 1cb86a6, 2026-12-24
  - label: this teacher, the fitted errors
    overrides: [evaluate.level=3, checkpoint=models/teacher_fitted_errors/model.pt, env.scan_noise.episode_fraction=1,
                env.scan_noise.model=models/teacher_fitted_errors/scan_error_model.npz]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 68.8, hurdle: 15.6, parkour: 59.4, step: 65.6}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: this teacher, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher_fitted_errors/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 62.5, hurdle: 18.8, parkour: 43.8, step: 75.0}
    picked: true
    held_out_seed: 2000
    measured: 1cb86a6, 2026-12-24
  - label: its start (models/teacher_scan_noise), the true scandots
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 84.4, step: 96.9}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: its start, the fitted errors
    overrides: [evaluate.level=3, checkpoint=models/teacher_scan_noise/model.pt, env.scan_noise.episode_fraction=1,
                env.scan_noise.model=models/teacher_fitted_errors/scan_error_model.npz]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 68.8, hurdle: 6.2, parkour: 53.1, step: 46.9}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: its start, student 84dffbb's estimates
    overrides: [evaluate.level=3, evaluate.policy=student, evaluate.student_actor=teacher,
                teacher=models/teacher_scan_noise/model.pt, "checkpoint={student-84dffbb.pt}"]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 40.6, hurdle: 12.5, parkour: 31.2, step: 50.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: the shipped teacher, the true scandots
    overrides: [evaluate.level=3]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 100.0, hurdle: 100.0, parkour: 93.8, step: 100.0}
    picked: false
    measured: 1cb86a6, 2026-12-24
  - label: the shipped teacher, the fitted errors
    overrides: [evaluate.level=3, env.scan_noise.episode_fraction=1,
                env.scan_noise.model=models/teacher_fitted_errors/scan_error_model.npz]
    terrain_seed: 1000
    episodes: 32
    figures: {flat: 100.0, gap: 34.4, hurdle: 6.2, parkour: 31.2, step: 21.9}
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
