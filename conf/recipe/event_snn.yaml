# @package _global_
# models/student/event_snn/model.pt (its card: models/student/event_snn/README.md): the full profile's DAgger from the
# campaign's 1 M-frame phase 0 (campaigns/event_snn/pretrained_1000000.pt: phases A and 0 of event_snn_campaign.yaml)
# with the raised-ground answers, seed 2, under randomised light, and 9 of the 32 robots on hurdles and 9 on parkour
# (5 / 5 / 9 / 9 / 4 over gap / step / hurdle / parkour / flat). About 35 min on one idle core, 45 min beside another
# run (500 iterations, 384000 env steps); model.pt is the mean of iterations 400-499 and reads its scan memory with
# the keys below. Paths are read from the working directory: run it from the repository root:
#   esparkour distill recipe=event_snn
defaults:
  - override /lighting: randomized
  - _self_

stage: distill  # the stage it is for: another stage refuses it
teacher: models/teacher/model.pt
checkpoint: campaigns/event_snn/pretrained_1000000.pt
seed: 2
threads: 1
sim:
  nthread: 1
terrain:
  types: [gap, step, hurdle, hurdle, parkour, parkour, flat]  # the robots go to the list's entries in turn
student:
  scan_raised_class: true
distill:
  model_memory:  # picked on the validation terrain after DAgger (422 points against 386 with the defaults)
    memory_answer_share: 0.5
    memory_decay: 0.8
