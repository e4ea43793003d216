# SLURM clusters through submitit (hydra/launcher=slurm). Set what your cluster needs on the command
# line or here: hydra.launcher.partition=..., hydra.launcher.account=..., hydra.launcher.timeout_min=...
defaults:
  - submitit_slurm

timeout_min: 720
cpus_per_task: 8
mem_gb: 32
nodes: 1
tasks_per_node: 1
partition: null
array_parallelism: 16
