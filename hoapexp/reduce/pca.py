"""Linear PCA reducer (scikit-learn), the baseline of NLPCA."""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA

from hoapexp.errors import DataError
from hoapexp.params import Number, OneOf
from hoapexp.reduce.base import Reducer


def check_X(X: np.ndarray, what: str, min_samples: int = 2) -> np.ndarray:
    """(T, D) finite float array, or a DataError naming the problem."""
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise DataError(what, f"expected a 2-D array (samples, channels), got shape {X.shape}")
    if len(X) < min_samples:
        raise DataError(what, f"only {len(X)} samples; at least {min_samples} are needed")
    bad = ~np.isfinite(X)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise DataError(what, f"{int(bad.sum())} NaN or infinite values (first at sample {r}, column {c})",
                        "clean the data first")
    return X


class PCAReducer(Reducer):
    """(T, D) -> (T, k) by principal components; ``pca_`` is the fitted sklearn PCA, ``n_components_`` k.

    ``selection="fixed"``: k = ``n_components``. ``selection="kaiser"``: the Kaiser-Guttman rule, every
    component whose variance is above the mean of all components' (one that carries more than an average
    channel's share), at least ``n_components`` and at most the channels.
    """

    params = {"n_components": Number(1, integer=True), "selection": OneOf("fixed", "kaiser")}

    def __init__(self, n_components: int = 3, selection: str = "fixed"):
        self.n_components = n_components
        self.selection = selection

    def fit(self, X: np.ndarray) -> PCAReducer:
        self.check_params()
        X = check_X(X, "PCA input")
        self.check_components(X.shape[1])
        k = int(self.n_components)
        if self.selection == "kaiser":
            ev = PCA().fit(X).explained_variance_
            k = min(max(k, int(np.sum(ev > ev.mean()))), X.shape[1])
        self.n_components_ = k
        self.pca_ = PCA(n_components=k).fit(X)
        self.reconstruction_error_ = float(np.mean((self.inverse_transform(self.transform(X)) - X) ** 2))
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        return self.pca_.transform(check_X(X, "PCA transform input", 1))

    def inverse_transform(self, Z: np.ndarray) -> np.ndarray:
        return self.pca_.inverse_transform(check_X(Z, "PCA inverse_transform input", 1))

    def encoder_params(self) -> list[tuple[np.ndarray, np.ndarray, str]]:
        C, mu = self.pca_.components_, self.pca_.mean_
        return [(C.copy(), -C @ mu, "linear")]

    def decoder_params(self) -> list[tuple[np.ndarray, np.ndarray, str]]:
        C, mu = self.pca_.components_, self.pca_.mean_
        return [(C.T.copy(), mu.copy(), "linear")]
