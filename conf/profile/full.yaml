# @package _global_
# The long CPU run: paper-sized teacher networks, DESIGN section 4 PPO settings except the epochs.
# Chosen for 2 cores with bench/ppo_settings.py (from scratch, 240 s each, same seed): 512 envs x 24
# steps x 2 epochs x 4 minibatches trained at 7214 env steps/s against 4712 with the paper's 5 epochs,
# and its policy scored the highest reward per step (0.0124 against 0.0115; 1024 envs x 2 epochs 0.0103,
# 256 envs x 5 epochs 0.0116). The teacher shipped so far trained its first 3830 iterations with 5.
profile: full
num_envs: 512
env:
  curriculum:
    # rehearsal: 15 % of episode ends go to a random level at or below the robot's. From iteration 6160
    # it lifted the teacher's level-3 hurdles from 6.2 to 81.2 % in 520 iterations (models/teacher/README.md)
    rehearsal_fraction: 0.15
teacher_training:
  iterations: 3000
  # a ceiling on the action noise: with entropy_coef 0.01 the std grew from 0.5 to 1.27 by iteration 6860, and
  # the noisy policy failed the gaps its deterministic self cleared, which held the curriculum back. Capped at
  # 0.6 (with entropy_coef=0) from 6981, the mean terrain level rose from 3.55 to 4.26 in 1000 iterations
  max_noise_std: 0.6
  num_steps_per_env: 24
  save_interval: 20
  ppo:
    num_learning_epochs: 2
distill:  # the shipped student's recipe (models/student/event_snn/README.md)
  warmup_iterations: 100
  dagger_iterations: 400
  mixing_iterations: 200
  # phase A: the actor alone on 256 robots without a camera, about 9 min on one core; its actor on the true yaw and
  # scandots cleared 62-97 % of level-3 obstacles, against 44-100 % for the student it replaced (session 11)
  actor_pretrain_iterations: 200
  vision_updates: 4
  vision_batch: 128
  # phase 0: 400000 teacher-driven frames streamed through a ring of 131072, each drawn twice on average, with half of
  # each batch mirrored (the shipped student's 2 passes over a store of 400000); DAgger's vision replay holds the last
  # 300 iterations' frames. Against 192000 frames over 3 passes, phase 0's held-out R^2 rose from 0.348 to 0.410
  # (session 17); against 64000 frames over 4 passes, 192000 lifted level-3 gaps from 21.9 to 59.4 % and parkour from
  # 31.2 to 50.0 % (session 16)
  pretrain_frames: 400000
  pretrain_reuse: 2
  pretrain_mirror: true
  vision_buffer: 300
  # model.pt: the mean of the checkpoints of the last fifth, 6 of them (iterations 400-499), which cleared 281, 256 and 228
  # points of level 3 (the five terrains' success %, summed) on three seeds where their final checkpoints cleared 203, 181
  # and 159 (sessions 17-18)
  average_fraction: 0.2
  # every scan loss weighs the scandots on raised ground (a hurdle's bar, a step up) 5 against 1 in their frame: on
  # three seeds level-3 hurdles rose to 21.9-43.8 %, against 0-12.5 % for three unweighted seeds, and the five types
  # summed to 272-316 points (mean 300) against 228-281 (mean 255) (sessions 20-21); at weight 10, 272 points
  scan_raised_weight: 5
