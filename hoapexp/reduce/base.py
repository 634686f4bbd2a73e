"""The contract every reducer keeps: ``__init__`` stores its hyper-parameters (declared in ``params``,
:mod:`hoapexp.params`), ``fit(X)`` checks them and X (T, D) and returns ``self``, ``transform(X)`` gives the
latent points (T, ``n_components``) and ``inverse_transform(Z)`` the (T, D) points they stand for;
``encoder_params()`` and ``decoder_params()`` give both maps as layers (W, b, activation)."""

from __future__ import annotations

import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.params import Component


class Reducer(Component):
    """The base of every reducer (the module doc)."""

    def check_components(self, n_channels: int) -> None:
        """Raise :class:`ConfigError` when ``n_components`` exceeds the input's channels."""
        if self.n_components > n_channels:
            raise ConfigError("n_components", self.n_components, f"at most the {n_channels} input channels")

    def fit(self, X: np.ndarray) -> Reducer:
        raise NotImplementedError

    def transform(self, X: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def inverse_transform(self, Z: np.ndarray) -> np.ndarray:
        raise NotImplementedError
