# Linear PCA to 3 components.
_target_: hoapexp.reduce.pca.PCAReducer
n_components: 3
# fixed: n_components; kaiser: every component above the mean component variance, at least n_components
selection: fixed
