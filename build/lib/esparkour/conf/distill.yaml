# esparkour distill
defaults:
  - common
  - profile: full
  - _self_

stage: distill
