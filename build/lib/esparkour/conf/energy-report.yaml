# esparkour energy-report
defaults:
  - common
  - profile: full
  - _self_

stage: energy-report
