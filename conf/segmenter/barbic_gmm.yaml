# Barbic et al. 2004: Gaussian mixture clustering of frames.
_target_: hoapexp.segment.barbic_gmm.BarbicGMM
n_components: null
max_components: 8
energy: 0.9
covariance_type: full
min_segment_s: 1.0
n_init: 3
seed: ${seed}
