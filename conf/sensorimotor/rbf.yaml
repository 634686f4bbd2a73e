# Time-delay RBF network (paper 1 Eq 9): gyro_{t+1} = F(gyro history, phase history).
_target_: hoapexp.regen.model.rbf.TimeDelayRBF
order: 2
n_centres: 60
width_scale: 1.0
ridge: 1.0e-06
input: theta
# k-means and bootstrap seed (null: the learning's, regen.seed or the run's seed)
seed: null
# theta only: also give F the phase steps theta_t - theta_{t-1}, ... as inputs (beyond the papers)
phase_steps: false
# the sensory state F predicts: [gyro] (the papers), or also tilt (torso roll, pitch), acc, yaw and angmom
# (the whole body's angular momentum); see hoapexp/regen/model/sensors.py. More than the gyro lets F be rolled out
# over an optimisers.<kind>.horizon, and the cost terms may then weigh the next channels too
sensors: [gyro]
# 1: one network; N > 1: N networks on bootstrap resamples, F their mean, a horizon objective averaging the
# members' rollout costs (so that the optimiser cannot exploit one network's error)
ensemble: 1
# rbf: the papers' network over the whole input; rbf_arx: units on the newest phase (or latent point), each
# an affine function of the state history and the phase steps (an RBF-ARX model; beyond the papers, see
# hoapexp/regen/model/rbf.py): its rollouts follow a change of rate far better
form: rbf
