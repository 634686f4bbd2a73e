# @package _global_
# walk_opt beyond the papers: F predicts a sensory state (the gyro and the torso's roll and pitch) instead
# of the gyro alone, the phase optimiser sums Gamma over F rolled out 10 control steps,
# and the faster gaits' interval may slow the gait (regen.speedup_floor). Measured against walk_opt in the
# notes of issue 5.
#   python -m hoapexp +experiment=walk_opt_state hydra.run.dir=DIR
#   python benchmarks/bench_walk_opt.py --run DIR
defaults:
  - walk_opt
  - _self_

sensorimotor:
  # sensors=[gyro,tilt,yaw] (the heading too) lowered the yaw ratio (0.78 and 0.79 for seeds 0 and 1,
  # against 0.83 and 0.91), but then latent3d fell (seed 0) and neither seed walked at 3x
  sensors: [gyro, tilt]
  order: 3
  n_centres: 150
# with an exact predictor (benchmarks/bench_lookahead.py) horizon 1 falls and horizon 10 lowers all three
# axes; lambdas (1, 2, 4) weigh the pitch and yaw rates, which the roll rate otherwise dominates
optimiser:
  horizon: 10
  lambdas: [1.0, 2.0, 4.0]
regen:
  # F must see what a sustained change of rate does, which a 10-step objective asks of it
  explore_hold_steps: 10
  exploration_runs: 4
  speedup_floor: 0.3
hydra:
  job:
    name: walk_opt_state
