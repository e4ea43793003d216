# esparkour pipeline
defaults:
  - common
  - profile: full
  - _self_

stage: pipeline
