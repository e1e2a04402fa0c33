# SLURM cluster through submitit: python -m pipeline -m hydra/launcher=slurm ...
# Adjust partition and account to your cluster.
defaults:
  - submitit_slurm
timeout_min: 120
cpus_per_task: 2
mem_gb: 8
nodes: 1
tasks_per_node: 1
partition: null
account: null
array_parallelism: 64
