# @package _global_
# models/student/depth_ann/model.pt (its card: models/student/depth_ann/README.md), the depth_ann baseline of issue #43
# (depth frames, an ordinary network: Extreme Parkour's student), distilled by the campaign's frozen recipe
# (event_snn_campaign.yaml) at the shipped student's scale: 400000 phase-0 frames each seen once, kept as
# pretrained_400000.pt like the campaign's first milestone, then DAgger; model.pt is the mean of iterations 400-499.
# 3.2 h on 2 cores beside the campaign (phase A 16 min, phase 0 2.1 h, DAgger 1 h). From the repository root:
#   esparkour distill recipe=depth_ann hydra.run.dir=runs/baselines/depth_ann
defaults:
  - override /student: depth_ann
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
