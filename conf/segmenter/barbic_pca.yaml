# Barbic et al. 2004: PCA projection-error segmentation.
_target_: hoapexp.segment.barbic_pca.BarbicPCA
window_s: 2.0
lag_s: 0.5
energy: 0.9
k_sigma: 3.0
warmup_s: 2.0
