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
  - override /hydra/launcher: joblib

task: regen
baselines: []
# the re-timed walk's phase advances 0.0524 rad per 10 ms step (2 pi / 1.2 s): with regen.phase_floor 0.8
# the interval is (0.8, 1.2) x that step. Wider intervals let the greedy one-step objective stall or rush
# the gait, and it falls (see the eps_theta sweep); regen.rate_cost does not replace the floor (with floor 0,
# eps 2x the step and rate_cost 0.1 every iteration fell)
optimiser:
  eps_theta: 0.021
# latent3d: a tube of 0.01 around the curve and eps 0.017 (on the re-timed walk eps 0.021 fell in all three
# iterations, 0.017 in the first). Until the qpOASES fix of issue 5's sixth session most latent NLPs stalled
# at their start (the grid's point). Solved properly, the greedy one-step latent optimiser is fragile: with
# a tube of 0.03 iterations 1 and 2 swayed (roll rate 3.4x the replay's) and 3 fell; with 0.01 iterations
# 1 and 2 walked (1.4x) and 3 fell (a latent-only run walked all three, as did 0.003)
regen:
  latent_eps_theta: 0.017
  latent:
    tube_radius: 0.01
hydra:
  job:
    name: walk_opt_paper
  launcher:
    n_jobs: 2
