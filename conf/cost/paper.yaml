# @package regen.cost
# The papers' objective (paper 1 Eqs 9-11): Gamma = lx w_x^2 + ly w_y^2 + lz w_z^2 on F's predicted gyro, for
# both optimisers. Terms: hoapexp.regen.objective (Predicted on any sensed channel, Rate, RateChange, Lag).
phase:
  gyro: {_target_: hoapexp.regen.objective.Predicted, channel: gyro, weights: [1.0, 1.0, 1.0]}
latent3d:
  gyro: {_target_: hoapexp.regen.objective.Predicted, channel: gyro, weights: [1.0, 1.0, 1.0]}
