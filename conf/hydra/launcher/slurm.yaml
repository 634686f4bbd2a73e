# A SLURM cluster through submitit: each job of a --multirun is a SLURM job.
#   python -m hoapexp +experiment=soccer_seg --multirun hydra/launcher=slurm hydra.launcher.partition=NAME \
#       segmenter.merge_ratio=1.5,2,3
# hydra/launcher=submitit_local runs the same jobs as local processes (how the tests check it).
defaults:
  - submitit_slurm

partition: null
timeout_min: 120
cpus_per_task: 2
mem_gb: 8
nodes: 1
tasks_per_node: 1
