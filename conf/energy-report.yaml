# esparkour energy-report: per-layer MACs, measured firing rates, SOPs and energy of the student, ANN vs SNN.
defaults:
  - common
  - profile: full
  - _self_

stage: energy-report
record:
  mcap: false
  rerun: false
