"""An MLP given by its weights as CasADi expressions, with a NumPy twin (same numbers to 1e-10).

The params format is the one ``NLPCA.decoder_params()`` / ``CNLPCA.decoder_params()`` return: a list of
layers ``[(W (out, in), b (out,), activation), ...]`` with activation "tanh" or "linear", applied in order:
``h = act(W @ h + b)``. For the NLPCA decoder (3-25-20) ``X = W2 @ tanh(W1 @ z + b1) + b2`` gives z-scored
joint angles; for the CNLPCA decoder the input is ``[p, q] = [sin theta, cos theta]`` and the output the
latent point z (3,) on the action's curve (``theta = atan2(p, q)``).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi
import numpy as np

from hoapexp.errors import DataError
from hoapexp.models_io import mlp_forward

ACTIVATIONS = ("tanh", "linear")
Layer = tuple[np.ndarray, np.ndarray, str]


def check_params(params: Sequence, source: str = "decoder params") -> list[Layer]:
    """Validate and copy a layer list to float arrays; raise DataError naming the bad layer."""
    if not isinstance(params, list | tuple) or len(params) == 0:
        raise DataError(source, "expected a non-empty list of (W, b, activation) layers")
    out: list[Layer] = []
    prev = None
    for i, layer in enumerate(params):
        if len(layer) != 3:
            raise DataError(source, f"layer {i} is not a (W, b, activation) triple")
        W = np.asarray(layer[0], dtype=float)
        b = np.asarray(layer[1], dtype=float).ravel()
        act = str(layer[2])
        if W.ndim != 2 or b.shape != (W.shape[0],):
            raise DataError(source, f"layer {i}: W {W.shape} and b {b.shape} do not match (out, in), (out,)")
        if act not in ACTIVATIONS:
            raise DataError(source, f"layer {i}: activation {act!r} unknown", "use 'tanh' or 'linear'")
        if prev is not None and W.shape[1] != prev:
            raise DataError(source, f"layer {i} takes {W.shape[1]} inputs but layer {i - 1} gives {prev}")
        if not (np.isfinite(W).all() and np.isfinite(b).all()):
            raise DataError(source, f"layer {i} has NaN or inf weights", "retrain the network")
        out.append((W, b, act))
        prev = W.shape[0]
    return out


def n_in(params: Sequence) -> int:
    """Input size of the network."""
    return int(np.asarray(params[0][0]).shape[1])


def n_out(params: Sequence) -> int:
    """Output size of the network."""
    return int(np.asarray(params[-1][0]).shape[0])


def mlp_numpy(params: Sequence, X: np.ndarray) -> np.ndarray:
    """Evaluate on (N, in) rows (or one (in,) vector) -> (N, out) (or (out,))."""
    layers = check_params(params)
    X = np.asarray(X, dtype=float)
    h = np.atleast_2d(X)
    if h.ndim != 2 or h.shape[1] != layers[0][0].shape[1]:
        raise DataError("MLP input", f"has shape {X.shape}, expected (N, {layers[0][0].shape[1]})")
    h = mlp_forward(layers, h)
    return h[0] if X.ndim == 1 else h


def mlp_casadi(params: Sequence, x: casadi.SX | casadi.MX) -> casadi.SX | casadi.MX:
    """The network as a CasADi expression of a column vector ``x`` (in,) -> (out,), or of n columns at once
    (in, n) -> (out, n)."""
    h = x
    for W, b, act in check_params(params):
        h = casadi.mtimes(casadi.DM(W), h) + casadi.repmat(casadi.DM(b), 1, h.shape[1])
        if act == "tanh":
            h = casadi.tanh(h)
    return h


def mlp_function(params: Sequence, name: str = "mlp") -> casadi.Function:
    """``casadi.Function(name, [x (in)], [y (out)])`` of the network."""
    x = casadi.SX.sym("x", n_in(params))
    return casadi.Function(name, [x], [mlp_casadi(params, x)], ["x"], ["y"])


def curve_casadi(curve_params: Sequence, theta: casadi.SX | casadi.MX) -> casadi.SX | casadi.MX:
    """CNLPCA decoder on the unit circle: theta -> z = decoder([sin theta, cos theta]); a row of n phases
    (1, n) gives (3, n)."""
    if n_in(curve_params) != 2:
        raise DataError(
            "curve params", f"the CNLPCA decoder takes {n_in(curve_params)} inputs, expected 2 (p, q)"
        )
    return mlp_casadi(curve_params, casadi.vertcat(casadi.sin(theta), casadi.cos(theta)))


def curve_numpy(curve_params: Sequence, theta: np.ndarray) -> np.ndarray:
    """(N,) phases -> (N, 3) curve points, the NumPy twin of :func:`curve_casadi`."""
    if n_in(curve_params) != 2:
        raise DataError(
            "curve params", f"the CNLPCA decoder takes {n_in(curve_params)} inputs, expected 2 (p, q)"
        )
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    return mlp_numpy(curve_params, np.stack([np.sin(th), np.cos(th)], axis=1))


def random_mlp(
    sizes: Sequence[int], activations: Sequence[str], scale: float = 1.0, seed: int = 0
) -> list[Layer]:
    """Random layers in the params format (tests and synthetic benchmarks): sizes [in, h1, ..., out]."""
    rng = np.random.default_rng(seed)
    return [
        (scale * rng.normal(size=(o, i)) / np.sqrt(i), 0.3 * rng.normal(size=o), a)
        for i, o, a in zip(sizes[:-1], sizes[1:], activations, strict=True)
    ]
