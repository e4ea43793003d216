# esparkour evaluate: fixed-level episodes per terrain type on a terrain seed not used in training.
defaults:
  - common
  - profile: full
  - _self_

stage: evaluate
record:
  mcap: true
  rerun: true
  robots: 5  # one per terrain type
  every_steps: 2  # 25 Hz (camera frames and episode ends always): keeps recording under 10 % of evaluate's time
