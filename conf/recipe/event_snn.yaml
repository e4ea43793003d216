# @package _global_
# models/student/event_snn/model.pt (its card: models/student/event_snn/README.md): the full profile's DAgger from the
# shipped pretrained.pt (phases A and 0 done, the raised-ground weight 5) with the raised-ground answers, seed 2, under
# randomised light. About 70 min on one core (500 iterations, 383000 env steps); model.pt is the mean of iterations
# 400-499. Paths are read from the working directory: run it from the repository root:
#   esparkour distill recipe=event_snn
defaults:
  - override /lighting: randomized
  - _self_

stage: distill  # the stage it is for: another stage refuses it
teacher: models/teacher/model.pt
checkpoint: models/student/event_snn/pretrained.pt
seed: 2
threads: 1
sim:
  nthread: 1
student:
  scan_raised_class: true
