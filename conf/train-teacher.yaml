# esparkour train-teacher: PPO teacher with privileged scandots and yaw targets (DESIGN section 4).
defaults:
  - common
  - profile: full
  - _self_
  - recipe: null  # recipe=NAME: one of conf/recipe/, the overrides that made a model (its card names it)

stage: train-teacher
record:  # a sampled rollout of one robot every 200 iterations (10 s), in MCAP and Rerun
  mcap: true
  rerun: true
  robots: 1
  every_iterations: 200
  steps: 500
