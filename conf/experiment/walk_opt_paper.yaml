# @package _global_
# The papers' setup: paper 1's segmentation (cnlpca, inline unless regen.segmentation_run names a finished
# one), a gyro-only F and the one-step Gamma; the plain replay against the phase and the latent optimiser,
# three learning iterations each, then 1.5x, 2x and 3x the cycle speed.
#   python -m hoapexp +experiment=walk_opt_paper regen.segmentation_run=DIR/segmentation \
#       regen.speedup.factors=[] --multirun optimisers.phase.eps_theta=0.01,0.021,0.03,0.04
defaults:
  - override /data: soccer
  - override /reducer: nlpca
  - override /segmenter: cnlpca
  - override /sensorimotor: rbf
  - override /cost: paper
  - override /hydra/launcher: local

task: regen
baselines: []
# the interval (0.8, 1.2) x the re-timed walk's phase step (0.0524 rad); latent3d its own, in a tube of 0.01
optimisers:
  phase: {eps_theta: 0.021}
  latent3d: {eps_theta: 0.017, tube_radius: 0.01}
hydra:
  job:
    name: walk_opt_paper
