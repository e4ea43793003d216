# @package _global_
# models/student/event_ann/model.pt (its card: models/student/event_ann/README.md), the event_ann baseline of issue #43
# (events, an ordinary network: ELU in place of spiking neurons), distilled by the campaign's frozen recipe
# (event_snn_campaign.yaml) at the shipped student's scale: 400000 phase-0 frames each seen once, kept as
# pretrained_400000.pt like the campaign's first milestone, then DAgger; model.pt is the mean of iterations 400-499.
# 2.1 h on 2 cores, niced beside other runs (phase A 27 min, phase 0 85 min, DAgger 12 min). From the repository
# root:
#   esparkour distill recipe=event_ann hydra.run.dir=runs/baselines/event_ann
defaults:
  - override /student: event_ann
  - override /lighting: randomized
  - _self_

stage: distill  # the stage it is for: another stage refuses it
teacher: models/teacher/model.pt
seed: 1
threads: 2
sim:
  nthread: 2
student:
  scan_raised_class: true
distill:
  pretrain_frames: 400000
  pretrain_reuse: 1
  pretrain_milestones: [400000]
  pretrain_report_every: 100000
