# @package _global_
# Tune the phase optimiser's weights on the default walk with Optuna (TPE): it minimises the final walk's
# mean gyro ratio to the plain replay (optimisers.phase.score), where the walk keeps the replay's distance and
# stays up (otherwise the trial counts as failed):
#   python -m hoapexp +experiment=tune_walk --multirun
defaults:
  - walk_opt
  - override /hydra/sweeper: optuna
  - _self_

objective: optimisers.phase.score
regen:
  optimisers: [phase]
  speedup: {factors: []}
  frames: false
hydra:
  job:
    name: tune_walk
  sweeper:
    direction: minimize
    study_name: tune_walk
    n_trials: 12
    n_jobs: 2
    sampler:
      seed: 0
    params:
      regen.cost.phase.gyro.weights.0: interval(2.0, 12.0)
      regen.cost.phase.gyro.weights.1: interval(4.0, 16.0)
      regen.cost.phase.gyro.weights.2: interval(12.0, 36.0)
      regen.cost.phase.lag.weight: interval(2.0, 10.0)
