# @package _global_
# Regenerate the walk that soccer_seg found and optimise it: the plain replay (baseline) against the phase
# optimiser and the 3-D latent optimiser, three learning iterations each, then the same at 1.5x, 2x and 3x
# the cycle speed; walk_opt_paper (the papers' setup) with what issue 5's notes found makes the targets hold
# (it was walk_opt_state until the 15th session; that name still gives it):
#   python -m hoapexp +experiment=walk_opt hydra.run.dir=DIR
#   python benchmarks/bench_walk_opt.py --run DIR
# - F is the RBF-ARX form of the time-delay RBF model (sensorimotor.form=rbf_arx): its units sit on the
#   phase, each an affine function of the sensory history and the phase steps, so that it follows a change
#   of rate; it predicts a sensory state (the gyro, the torso's roll and pitch, the accelerometer), not the
#   gyro alone, so that it can be rolled out;
# - the phase optimiser sums Gamma over F rolled out 10 control steps (the yaw rate over the first 5), with
#   the yaw rate weighted most (compiled with gcc), on an F that explored with a new random phase step every
#   control step;
# - a lag cost (regen.lag_cost) pulls the phase towards the plain replay's schedule, so the optimiser slows
#   where the predicted gyro is high only if it catches up where it is low, and the walk keeps its distance;
# - the faster gaits may slow down (regen.speedup_floor, no lag cost there), and there the optimiser scores
#   each candidate as its rate held over 40 steps (regen.speedup_phase; the latent optimiser over 20,
#   regen.speedup_latent), so that it sees where a rate leads.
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
  # 10 steps (100 ms) see what a phase step does to the pitch rate, which a 5-step horizon raised by 9-13%
  # on every learning seed (the pitch rate rises between 3 and 8 Hz); the yaw weight on the first 5 steps
  # only. With regen.explore_hold_steps 1 and lag cost 6, on the default walk (regen.retime.seed=0), 47 of
  # the 48 1x targets held over learning seeds 0-7, every one on seeds 0-6 (5 steps with [4, 2, 12], lag
  # cost 3 and exploration held 10 steps: 32 of 48, the pitch rate 1.09-1.13 of the replay's): the rates
  # 0.849 / 0.984 / 0.691 of the replay's on average, its angular momentum 0.987, 0.10% farther (seed 7
  # 0.01% short). At 3x it walked on seeds 1 and 2 of 0-2 (the 5-step preset on seed 0). With exploration
  # held 10 steps a 10-step horizon ([4, 10, 20], lag cost 5) missed the yaw target on seeds 0 and 1
  # (0.74-0.75), and F's pick among 9 candidates was further from the simulator's (regret 0.10 against
  # 0.04, bench_lookahead.py --model-check); with exploration held 1 step those weights raised the roll
  # rate and the angular momentum (notes of issue 5's 15th session)
  horizon: 10
  lambdas: [6.0, 10.0, 24.0]
  lambda_steps: [10, 10, 5]
  # gcc-compiled grid and NLP: the same answers, about 2.3x faster a step with this F (needs gcc)
  compile: true
  # a 9-point grid and tol 1e-6 (in s, about the last step: 2e-8 rad of theta): the NLP still matched the
  # dense grid on every checked step, and the solve keeps under 1 ms (notes of issue 5)
  n_grid: 8
  tol: 1.0e-06
regen:
  # frames of the three walks side by side (paper 1 Fig 11; about 8 s offscreen, and a warning, not a
  # failure, where there is no GL)
  frames: true
  lag_cost: 6.0
  lag_steps: 10.0
  speedup_lag_cost: 0.0
  # the phase optimiser's F explores with a new random phase step every control step: its 10-step objective
  # scores one step's change, followed by the nominal rate; the latent optimiser's F and the faster gaits'
  # keep steps held 10 control steps (they must see what a sustained change of rate does; with hold 1 the
  # latent optimiser's roll rate rose 28% and it fell at 2x, the phase optimiser fell at 3x)
  explore_hold_steps: 1
  latent_explore_hold_steps: 10
  exploration_runs: 4
  speedup_floor: 0.3
  # the faster gaits have their own objective: each candidate rate held over 40 steps, with the 5-step
  # preset's weights on every step. With this F (exploring anew each control step) it walked at 3x on
  # each of learning seeds 0-2 and at 1.5x on each, and fell at 2x (where the replay walks) on seeds 0 and
  # 2; 30 steps walked at 3x on seeds 1 and 2, at 1.5x on 0-2, at 2x on 0 and 1; 20 steps fell at 2x on
  # seeds 0 and 1 and at 1.5x on seed 1 (notes of issue 5's 15th session; the 5-step preset with 30 steps
  # had walked at 3x on seed 0 of 0-2)
  speedup_phase: {horizon: 40, rollout_rate: held, lambdas: [4.0, 2.0, 12.0], lambda_steps: null}
  # latent3d: its objective is the 5-step form of the phase optimiser's (until issue 5's 15th session the
  # phase optimiser's own), Gamma summed over F rolled out 5 steps with a lag cost (regen.latent_lag_cost),
  # with its own lambdas [2, 2, 6]: on the default walk they hold all six targets on seed 0, the
  # default (its angular momentum 0.999 of the replay's: 1.004 with [2, 2, 5], 1.001 with [2, 2, 7]); over
  # seeds 0-5 it walked at 1.5x, 2x and 3x on 5, 5 and 3 of them, against 4, 6 and 1 with [2, 2, 8]. Over
  # learning seeds 0-7 at 1x they are no better than [2, 2, 8]: 29 of the 48 targets held, against 30 (16
  # against 14 on seeds 0-3, 13 against 16 on seeds 4-7; [3, 2, 6] held 14 on seeds 0-3; exploring off the
  # curve as well, regen.latent_explore_runs=2, 14; notes of issue 5's 13th session). [4, 2, 12] and
  # [4, 4, 12] had held 12 and 14 of 24 on seeds 1-4, against 13 with [2, 2, 8] (its tenth session). A tube of
  # 0.01 around the curve (as walk_opt_paper's): with this objective it lowered the yaw rate more than a
  # tube of 0.003 on each of seeds 0-7, each with its own replay (mean ratio 0.668 against 0.707; at most
  # 0.71 on 8 seeds against 4); the roll, pitch, distance and angular-momentum targets held
  # on as many seeds as before (notes of issue 5's ninth session; 0.003 had been chosen for the one-step
  # objective, which swayed and fell with 0.01). L-BFGS with tol 1e-4: the exact Hessian through the
  # rollout took about 13 ms a step; compiled with gcc, as the phase optimiser: the same answers, 4.9 -> 3.7
  # ms a step (notes of issue 5)
  latent:
    tube_radius: 0.01
    horizon: 5
    lambdas: [2.0, 2.0, 6.0]
    hessian: limited-memory
    tol: 1.0e-04
    compile: true
  latent_lag_cost: 3.0
  # at the faster gaits the latent optimiser, too, scores each candidate as its rate held over the horizon,
  # 20 steps (the phase optimiser had 30 then): with 20 it walked at 1.5x, 2x and 3x on seed 1 and fell at
  # 3x on seed 2; with 30 it fell at 3x on seeds 0, 1 and 2 (and at 1.5x on seed 1); with its 1x settings it
  # fell at all three speeds (seed 0). Notes of issue 5's eighth session
  speedup_latent: {horizon: 20, rollout_rate: held}
hydra:
  job:
    name: walk_opt
