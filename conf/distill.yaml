# esparkour distill: a student on event frames (or depth) from the teacher: warm-up, then DAgger.
defaults:
  - common
  - profile: full
  - _self_
  - recipe: null  # recipe=NAME: one of conf/recipe/, the overrides that made a model (its card names it)

stage: distill
num_envs: 32  # the paper's
env:
  curriculum:
    enabled: false  # frozen while distilling: each robot keeps its level
    max_init_level: 6  # levels 0-6 (evaluation uses 3 and 6); the teacher mostly fails above
    resample: true  # each episode end draws a new level and track: 32 robots see many of the 20 tracks a level has
terrain:
  columns_per_type: 4  # tracks of each type per level (the mixed terrain has 1)
record:  # a sampled rollout of one robot every 100 iterations (5 s), in MCAP and Rerun
  mcap: true
  rerun: true
  robots: 1
  every_iterations: 100
  steps: 250
