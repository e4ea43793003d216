# @package _global_
# The event_snn distillation campaign of issue #43, as `campaigns/run.sh event_snn` runs it: the shipped student's recipe
# from the shipped teacher, phase 0 streamed on 4 M fresh frames each seen once and kept at 0.4, 1, 2 and 4 M frames as
# pretrained_<frames>.pt, then DAgger. About 13 h on 2 cores (phase 0 at 83-98 frames/s, then 45 min of DAgger). No
# card yet (it may replace models/student/event_snn/); its page: docs/findings/distillation-campaign.md. From the
# repository root:
#   esparkour distill recipe=event_snn_campaign hydra.run.dir=runs/campaign/event_snn
defaults:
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
  pretrain_frames: 4000000
  pretrain_reuse: 1
  pretrain_milestones: [400000, 1000000, 2000000, 4000000]
  pretrain_report_every: 100000
