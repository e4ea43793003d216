# @package _global_
# models/teacher_fitted_errors/model.pt (its card: models/teacher_fitted_errors/README.md): the scan-noise teacher
# after PPO in which 80 % of episodes hand its actor the scandots through a student's fitted error model
# (models/teacher_fitted_errors/scan_error_model.npz), with the shipped teacher's last run's settings. 480 iterations
# (5.9 M env steps, 37 min on 2 cores); model.pt is the run's last checkpoint, model_12759.pt. Paths are read from the
# working directory: run it from the repository root:
#   esparkour train-teacher recipe=teacher_fitted_errors
stage: train-teacher  # the stage it is for: another stage refuses it
checkpoint: models/teacher_scan_noise/model.pt
threads: 2
sim:
  nthread: 2
terrain:
  types: [gap, gap, step, hurdle, parkour, flat]
  columns_per_type: 4
env:
  curriculum:
    enabled: false
    resample: true
    min_init_level: 3
    max_init_level: 7
  commands:
    speed_range: [0.8, 1.5]
  scan_noise:
    episode_fraction: 0.8
    model: models/teacher_fitted_errors/scan_error_model.npz
teacher_training:
  iterations: 12760
  ppo:
    entropy_coef: 0.0
