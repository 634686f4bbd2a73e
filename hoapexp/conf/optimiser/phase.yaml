# Per step: theta_t in (theta_{t-1}, theta_{t-1}+eps_theta] minimising the predicted gyro (CasADi NLP).
_target_: hoapexp.regen.optim_phase.PhaseOptimiser
eps_theta: 0.1
# Gamma = sum_i lambda_i w_i^2: lx, ly, lz on the predicted gyro; more weights go on the predicted state's
# next values, in sensorimotor.sensors' order (e.g. sensors [gyro, angmom]: six weights)
lambdas: [1.0, 1.0, 1.0]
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
# objective; more sums Gamma over the predicted readings (benchmarks/bench_lookahead.py: with an exact
# predictor, horizon 1 falls on the default walk)
horizon: 1
# horizon > 1: the rollout through F's dense MX form (false: its scalar SX expression, about 10x slower)
dense_rollout: true
# horizon > 1: the rollout's later steps advance by the nominal step, or "held": by theta_t's own step (each
# candidate scored as its rate kept over the horizon; see regen.speedup_phase)
rollout_rate: nominal
# horizon > 1: per weight of lambdas, the first so many rollout steps it counts on (null: all horizon steps),
# e.g. [10, 10, 5]: roll and pitch over 10 steps, the yaw rate over the first 5
lambda_steps: null
