# @package _global_
# The event_ann baseline of issue #43 (events, an ordinary network: ELU in place of spiking neurons), distilled by the
# campaign's frozen recipe (event_snn_campaign.yaml) at the shipped student's scale: 400000 phase-0 frames each seen
# once, kept as pretrained_400000.pt like the campaign's first milestone, then DAgger. About 2.5 h on 2 cores (phase A
# 6 min, phase 0 1.2 h at the campaign's rate, DAgger 45 min); not yet run in full, so no card yet (its page:
# docs/findings/distillation-campaign.md). From the repository root:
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
