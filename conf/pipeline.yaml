# esparkour pipeline: the paper's tables. pipeline.train=none (the default) measures the shipped models
# (models/teacher/model.pt, models/student/NAME/model.pt) at the full profile's protocol; pipeline.train=quick
# distils quick students first (a smoke test in minutes), pipeline.train=full at the full profile (hours).
defaults:
  - common
  - _self_

stage: pipeline
