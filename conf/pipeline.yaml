# esparkour pipeline: the whole paper on this machine. The quick profile starts from the shipped
# teacher (models/teacher/model.pt; training a quick one only if it is missing).
defaults:
  - common
  - profile: quick
  - _self_

stage: pipeline
