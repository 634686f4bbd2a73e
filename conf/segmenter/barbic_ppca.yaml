# Barbic et al. 2004: probabilistic PCA, Mahalanobis distance peaks.
_target_: hoapexp.segment.barbic_ppca.BarbicPPCA
window_s: 1.25
step_s: 0.08333333333333333
initial_s: 1.25
energy: 0.95
peak_rise: 15.0
