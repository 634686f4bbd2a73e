# The presets' launcher: joblib, two jobs at a time (this machine's cores; each job runs on one thread).
# hydra/launcher=ray or hydra/launcher=slurm replaces it whole.
defaults:
  - joblib

n_jobs: 2
