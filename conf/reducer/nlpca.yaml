# Nonlinear PCA (Kramer): D-25-3-25-D autoencoder in torch, tanh hidden layers.
_target_: hoapexp.reduce.nlpca.NLPCA
hidden: 25
n_components: 3
max_iter: 1000
weight_decay: 1.0e-05
init_scale: 1.0
seed: ${seed}
progress: ${progress}
