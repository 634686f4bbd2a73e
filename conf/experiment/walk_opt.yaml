# @package _global_
# The walk study with the settings whose targets hold (docs/regeneration.md): F in the RBF-ARX form on gyro,
# tilt and acc; the optimisers score F rolled out (10 and 5 steps) with a lag term (cost/walk) and learn on
# top of the gyro-feedback stabiliser, whose stabilised replay is their peer. At the faster gaits the phase
# optimiser may slow down, scores each candidate rate held over 40 steps and lags behind the fastest
# followable schedule; the latent optimiser finds the gait's new cycle (regen.speedup.cycle) and optimises
# each step around it as around the recorded one at 1x.
#   python -m hoapexp +experiment=walk_opt hydra.run.dir=DIR; python benchmarks/bench_walk_opt.py --run DIR
defaults:
  - walk_opt_paper
  - override /cost: walk
  - override /stabiliser: gyro_feedback
  - _self_

sensorimotor: {form: rbf_arx, sensors: [gyro, tilt, acc], order: 4, n_centres: 32, width_scale: 1.0, ridge: 0.01}
optimisers:
  phase: {horizon: 10, compile: true, n_grid: 8, tol: 1.0e-06}
  latent3d: {tube_radius: 0.01, horizon: 5, hessian: limited-memory, tol: 1.0e-04, compile: true}
regen:
  frames: true
  stabilise_optimisers: true
  explore: {runs: 4, hold_steps: 1, latent_hold_steps: 10}
  speedup:
    floor: 0.3
    phase: {horizon: 40, rollout_rate: held}
    cost:
      phase: {gyro: {weights: [4.0, 2.0, 12.0], steps: null}}
hydra:
  job:
    name: walk_opt
