# esparkour sensor-preview: depth and event frames of one robot under every lighting condition.
defaults:
  - common
  - _self_

stage: sensor-preview
terrain:
  types: [step]
evaluate:
  level: 5
