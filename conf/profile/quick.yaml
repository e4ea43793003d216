# @package _global_
# At most 10 minutes on 2 cores: small networks, fewer epochs, easy levels only.
profile: quick
num_envs: 256
terrain:  # levels 0-3 of the 10-level scale
  num_levels: 4
env:
  curriculum:
    max_init_level: 0
teacher_training:
  iterations: 450
  num_steps_per_env: 24
  save_interval: 20
  actor_hidden: [128, 128, 128]
  critic_hidden: [128, 128, 128]
  ppo:
    learning_rate: 1.0e-3
    num_learning_epochs: 3
distill:
  warmup_iterations: 15
  dagger_iterations: 45
  mixing_iterations: 20
evaluate:
  episodes: 8
