# Settings every stage shares: where runs go, and the default world.
defaults:
  - experiment_schema
  - terrain: mixed
  - robot: go1
  - sim: default
  - lighting: normal
  - student: event_snn
  - neuron: if
  - encoder: cnn
  - _self_

hydra:
  run:
    dir: runs/${stage}/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: runs/${stage}/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
