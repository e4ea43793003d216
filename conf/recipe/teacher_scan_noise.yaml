# @package _global_
# models/teacher_scan_noise/model.pt (its card: models/teacher_scan_noise/README.md): the shipped teacher after PPO on
# degraded scandots in 80 % of episodes, with the shipped teacher's last run's settings. The run was stopped at
# iteration 12295; model.pt is its model_12280.pt, 480 iterations (5.9 M env steps, 25 min on 2 cores). Paths are read
# from the working directory: run it from the repository root:
#   esparkour train-teacher recipe=teacher_scan_noise
stage: train-teacher  # the stage it is for: another stage refuses it
checkpoint: models/teacher/model.pt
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
    shift_m: [-0.15, 0.15]
    blur_cells: [0, 1.5]
    gain: [0.3, 1.0]
    std: 0.05
teacher_training:
  iterations: 12400
  ppo:
    entropy_coef: 0.0
