# @package _global_
# The long CPU run: paper-sized teacher networks, DESIGN section 4 PPO settings.
profile: full
num_envs: 512
teacher_training:
  iterations: 3000
  num_steps_per_env: 24
  save_interval: 20
distill:
  warmup_iterations: 100
  dagger_iterations: 900
  mixing_iterations: 300
