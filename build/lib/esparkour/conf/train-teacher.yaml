# esparkour train-teacher: PPO teacher with privileged scandots and yaw targets (DESIGN section 4).
defaults:
  - common
  - profile: full
  - _self_

stage: train-teacher
