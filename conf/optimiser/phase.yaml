# Per step: theta_t in (theta_{t-1}, theta_{t-1}+eps_theta] minimising the predicted gyro (CasADi NLP).
_target_: hoapexp.regen.optimise.phase.PhaseOptimiser
eps_theta: 0.1
solver: sqpmethod
n_grid: 16
dense_grid: 2000
compile: false
n_starts: 1
max_iter: 30
tol: 1.0e-08
s_min: 1.0e-06
hessian: limited-memory
qpsol: qrqp
# control steps F is rolled out over (theta_t, then the gait's nominal step): 1 is the papers' one-step
# objective; more sums Gamma over the predicted readings (benchmarks/bench_lookahead.py compares horizons
# with an exact predictor)
horizon: 1
# horizon > 1: the rollout through F's dense MX form (false: its scalar SX expression, slower)
dense_rollout: true
# horizon > 1: the rollout's later steps advance by the nominal step, or "held": by theta_t's own step (each
# candidate scored as its rate kept over the horizon; see regen.speedup.phase)
rollout_rate: nominal
