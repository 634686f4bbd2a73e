# @package regen.cost
# walk_opt's objective: Gamma over the rollout (the yaw rate on its first 5 steps only) and a pull towards
# the plain replay's schedule, 10 nominal steps of lag costing the weight.
phase:
  gyro: {_target_: hoapexp.regen.objective.Predicted, channel: gyro, weights: [6.0, 10.0, 24.0],
         steps: [10, 10, 5]}
  lag: {_target_: hoapexp.regen.objective.Lag, weight: 6.0, steps: 10.0}
latent3d:
  gyro: {_target_: hoapexp.regen.objective.Predicted, channel: gyro, weights: [2.0, 2.0, 6.0]}
  lag: {_target_: hoapexp.regen.objective.Lag, weight: 3.0, steps: 10.0}
