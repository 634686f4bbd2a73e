# @package _global_
# Regenerate the walk that paper 1's segmentation (segmenter cnlpca) finds and optimise it: the plain replay (baseline)
# against the phase optimiser and the 3-D latent optimiser, three learning iterations each, then the same at
# 1.5x, 2x and 3x the cycle speed. It builds on walk_opt_paper (the papers' setup) with:
#   python -m hoapexp +experiment=walk_opt hydra.run.dir=DIR
#   python benchmarks/bench_walk_opt.py --run DIR
# - F in the RBF-ARX form (sensorimotor.form=rbf_arx): its units sit on the phase, each an affine function of
#   the sensory history and the phase steps, so that it follows a change of rate; it predicts a sensory
#   state (the gyro, the torso's roll and pitch, the accelerometer), so that it can be rolled out;
# - the phase optimiser sums Gamma over F rolled out 10 control steps (the yaw rate over the first 5), on an
#   F that explored with a new random phase step every control step;
# - a lag cost (regen.lag_cost) pulls the phase towards the plain replay's schedule, so the optimiser slows
#   where the predicted gyro is high only if it catches up where it is low;
# - the faster gaits may slow down (regen.speedup_floor, no lag cost there), and there each candidate rate is
#   scored as held over 40 steps (regen.speedup_phase; the latent optimiser over 20, regen.speedup_latent).
defaults:
  - walk_opt_paper
  - _self_

sensorimotor:
  form: rbf_arx
  sensors: [gyro, tilt, acc]
  order: 4
  n_centres: 32
  width_scale: 1.0
  ridge: 0.01
optimiser:
  # Gamma summed over F rolled out 10 steps (100 ms: long enough to see what a phase step does to the pitch
  # rate, which rises between 3 and 8 Hz); weights roll, pitch, yaw, the yaw weight on the first 5 steps
  horizon: 10
  lambdas: [6.0, 10.0, 24.0]
  lambda_steps: [10, 10, 5]
  # gcc-compiled grid and NLP (the same answers, faster; needs gcc)
  compile: true
  # a 9-point grid seeds the NLP; tol 1e-6 on the phase step (about 2e-8 rad of theta)
  n_grid: 8
  tol: 1.0e-06
regen:
  # frames of the three walks side by side (paper 1 Fig 11; about 8 s offscreen, and a warning, not a
  # failure, where there is no GL)
  frames: true
  lag_cost: 6.0
  lag_steps: 10.0
  speedup_lag_cost: 0.0
  # the phase optimiser's F explores with a new random phase step every control step (its 10-step objective
  # scores one step's change followed by the nominal rate); the latent optimiser's F and the faster gaits'
  # hold each step 10 control steps (they must see what a sustained change of rate does)
  explore_hold_steps: 1
  latent_explore_hold_steps: 10
  exploration_runs: 4
  speedup_floor: 0.3
  # the faster gaits' own objective: each candidate rate held over 40 steps, the same weights on every step
  speedup_phase: {horizon: 40, rollout_rate: held, lambdas: [4.0, 2.0, 12.0], lambda_steps: null}
  # latent3d: Gamma summed over F rolled out 5 steps with its own lag cost (regen.latent_lag_cost) and
  # weights, in a tube of 0.01 around the curve; L-BFGS (limited-memory Hessian) with tol 1e-4, compiled
  latent:
    tube_radius: 0.01
    horizon: 5
    lambdas: [2.0, 2.0, 6.0]
    hessian: limited-memory
    tol: 1.0e-04
    compile: true
  latent_lag_cost: 3.0
  # at the faster gaits the latent optimiser, too, scores each candidate as its rate held over 20 steps
  speedup_latent: {horizon: 20, rollout_rate: held}
hydra:
  job:
    name: walk_opt
