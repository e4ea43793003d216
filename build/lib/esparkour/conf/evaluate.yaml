# esparkour evaluate: fixed-level episodes per terrain type on a terrain seed not used in training.
defaults:
  - common
  - profile: full
  - _self_

stage: evaluate
