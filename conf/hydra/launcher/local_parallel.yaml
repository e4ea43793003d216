# Local parallel sweeps: one process per job with joblib (hydra/launcher=local_parallel).
# Each esparkour job already uses both cores of a small machine; raise n_jobs on bigger ones.
defaults:
  - joblib

n_jobs: 2
