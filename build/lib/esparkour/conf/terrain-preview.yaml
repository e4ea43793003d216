# esparkour terrain-preview: a top-down PNG of the generated terrain grid.
defaults:
  - common
  - _self_

stage: terrain-preview
