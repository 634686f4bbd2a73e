# @package _global_
# Tune the human-motion segmenter on a labelled recording with Optuna (TPE): it maximises the cut F1 after
# merging (a cut inside an annotated window counts):
#   python -m hoapexp +experiment=tune_segment data.path=FILE data.rate_hz=120 data.labels=LABELS.csv --multirun
# Each trial is a run folder; the best parameters land in the sweep folder's optimization_results.yaml.
defaults:
  - segment_mocap
  - override /hydra/sweeper: optuna
  - _self_

objective: after_merge.f1_window
baselines: []
figures: false
hydra:
  job:
    name: tune_segment
  sweeper:
    direction: maximize
    study_name: tune_segment
    n_trials: 20
    n_jobs: 2
    sampler:
      seed: 0
    params:
      segmenter.merge_ratio: interval(1.5, 16.0)
      segmenter.transition_ratio: interval(2.0, 16.0)
      segmenter.min_cycles: interval(1.0, 3.0)
