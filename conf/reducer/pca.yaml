# Linear PCA to 3 components.
_target_: hoapexp.reduce.pca.PCAReducer
n_components: 3
