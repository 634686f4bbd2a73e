# Per step: the 3-D latent point near the action's curve, joint limits kept (CasADi NLP).
_target_: hoapexp.regen.optimise.latent.Latent3DOptimiser
eps_theta: 0.1
tube_radius: 0.1
solver: sqpmethod
n_grid: 16
dense_grid: 2000
compile: false
max_iter: 50
tol: 1.0e-08
s_min: 1.0e-06
feas_tol: 1.0e-06
hessian: exact
qpsol: qpoases
# control steps F is rolled out over (z_t, then the curve at the action's own phase step with z_t's offset
# from the curve held): 1 is the one-step objective
horizon: 1
# with a horizon, how the rollout's later steps advance: "nominal" (the action's own phase step) or "held"
# (theta_t's own step kept: a long horizon sees where a rate leads; see regen.speedup.latent3d)
rollout_rate: nominal
