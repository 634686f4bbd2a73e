# @package _global_
# The papers' setup: regenerate the walk that paper 1's segmentation (segmenter cnlpca) finds and optimise
# it, the plain replay (baseline) against the phase optimiser (paper 1 section 5, paper 2: a gyro-only F, the
# one-step objective) and the 3-D latent optimiser, three learning iterations each, then the same at 1.5x,
# 2x and 3x the cycle speed. The segmentation runs inline unless regen.segmentation_run names a finished
# segmentation folder. walk_opt builds on it (the settings whose targets hold).
#   python -m hoapexp +experiment=walk_opt_paper hydra.run.dir=DIR
#   python -m hoapexp +experiment=walk_opt_paper regen.segmentation_run=DIR/segmentation regen.speedups=[] \
#       --multirun optimiser.eps_theta=0.01,0.021,0.03,0.04
#   python experiments/eps_sweep.py outputs/multirun/<date>
defaults:
  - override /data: soccer
  - override /reducer: nlpca
  - override /segmenter: cnlpca
  - override /sensorimotor: rbf
  - override /optimiser: phase
  - override /hydra/launcher: local

task: regen
baselines: []
# the re-timed walk's phase advances 0.0524 rad per 10 ms step (2 pi / 1.2 s): with regen.phase_floor 0.8
# the interval is (0.8, 1.2) x that step; wider intervals let the greedy one-step objective stall or rush
# the gait (the eps_theta sweep shows where it falls)
optimiser:
  eps_theta: 0.021
# latent3d: its own phase interval (regen.latent_eps_theta) and a tube of 0.01 around the curve; the greedy
# one-step latent objective sways with wider tubes
regen:
  latent_eps_theta: 0.017
  latent:
    tube_radius: 0.01
hydra:
  job:
    name: walk_opt_paper
