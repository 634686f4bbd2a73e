"""CNLPCA: Kirby and Miranda's auto-encoder with a circular bottleneck (paper 1, Eqs 2-4), in torch.

Network 3-h-2-h-3 (h = 3 in the paper): tanh encoding layer, a linear pair (p0, q0) put on the unit circle
``r = sqrt(p0^2 + q0^2), p = p0 / r, q = q0 / r`` so the pair is one angle ``theta = atan2(p, q)``, a tanh
decoding layer and a linear output. It learns one closed curve through 3-D latent points.

Why hand-written gradients: the net has 41 weights and is trained thousands of times during incremental
segmentation; a torch autograd graph costs more than the arithmetic at this size. The forward and backward
passes below are plain torch float64 tensor algebra (checked against autograd in the tests), and the
full-batch L-BFGS (hoapexp.segment.lbfgs) works on zero-copy views of the parameter vector.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

from hoapexp.errors import DataError
from hoapexp.params import Component, Number, OneOf
from hoapexp.segment.lbfgs import lbfgs

_EPS_R = 1e-12  # guards r = |(p0, q0)| against 0 (a point exactly at the encoder's centre)


@functools.lru_cache(maxsize=64)
def _layout(h: int, d: int = 3, k: int = 2) -> tuple[tuple[int, int, tuple[int, ...]], ...]:
    """(start, end, shape) of each weight in the flat vector of a d-h-k-h-d net (k = 2: the circle)."""
    out, i = [], 0
    for shp in [(h, d), (h,), (k, h), (k,), (h, k), (h,), (d, h), (d,)]:
        k = int(np.prod(shp))
        out.append((i, i + k, shp))
        i += k
    return tuple(out)


def _check_z(z: np.ndarray, what: str = "latent points", d: int | None = 3) -> np.ndarray:
    """(N, d) finite float array (any d >= 1 when d is None)."""
    z = np.asarray(z, dtype=np.float64)
    if z.ndim != 2 or (z.shape[1] != d if d is not None else z.shape[1] < 1):
        raise DataError(what, f"expected shape (N, {d or 'd'}), got {z.shape}")
    if not np.isfinite(z).all():
        raise DataError(what, "contains NaN or infinite values", "clean the data first")
    return z


def _loss_grad(flat, xt, layout, wd: float, tanh, sqrt, cat, closed: bool = True):
    """Loss = mean squared error over all N*d entries + wd * |weights|^2, and its gradient by hand.

    Written once for torch tensors and numpy arrays alike (``tanh``, ``sqrt``, ``cat`` of the library).
    Column layout: xt (d, N), activations (units, N), so the reductions run along contiguous rows.
    ``closed``: the two bottleneck units are put on the unit circle (CNLPCA); otherwise the one bottleneck
    unit is linear (an open curve, Kramer's NLPCA with a 1-D bottleneck).
    """
    W1, b1, W2, b2, W3, b3, W4, b4 = [flat[a:b].reshape(shp) for a, b, shp in layout]
    h1 = tanh(W1 @ xt + b1[:, None])
    pq0 = W2 @ h1 + b2[:, None]
    if closed:
        r = sqrt(pq0[0] * pq0[0] + pq0[1] * pq0[1] + _EPS_R)
        pq = pq0 / r
    else:
        pq = pq0
    h3 = tanh(W3 @ pq + b3[:, None])
    err = W4 @ h3 + b4[:, None] - xt
    m = err.shape[0] * err.shape[1]
    loss = float((err * err).sum()) / m
    dy = err * (2.0 / m)
    da3 = (W4.T @ dy) * (1.0 - h3 * h3)
    dpq = W3.T @ da3
    # derivative of the projection onto the unit circle: (I - pq pq^T) / r
    dpq0 = (dpq - pq * (dpq[0] * pq[0] + dpq[1] * pq[1])) / r if closed else dpq
    da1 = (W2.T @ dpq0) * (1.0 - h1 * h1)
    gW1, gW2, gW3, gW4 = da1 @ xt.T, dpq0 @ h1.T, da3 @ pq.T, dy @ h3.T
    if wd > 0:
        loss += wd * float((W1 * W1).sum() + (W2 * W2).sum() + (W3 * W3).sum() + (W4 * W4).sum())
        gW1, gW2, gW3, gW4 = gW1 + 2 * wd * W1, gW2 + 2 * wd * W2, gW3 + 2 * wd * W3, gW4 + 2 * wd * W4
    grads = (gW1, da1.sum(1), gW2, dpq0.sum(1), gW3, da3.sum(1), gW4, dy.sum(1))
    return loss, cat([t.reshape(-1) for t in grads])


def _principal_encoder(xn: np.ndarray, h: int, g: float, rng: np.random.Generator
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Principal axes U (d, d) and their spreads sd (d,) of normalised data xn (N, d), largest first, and
    a first layer W1 (h, d) whose first units read the principal scores with gain g (the rest random)."""
    d = xn.shape[1]
    cov = np.cov(xn.T).reshape(d, d) if len(xn) > 1 else np.eye(d)
    ev, U = np.linalg.eigh(cov)
    order = np.argsort(ev)[::-1]
    ev, U = np.maximum(ev[order], 1e-12), U[:, order]
    sd = np.sqrt(ev)
    W1 = rng.normal(0.0, 0.1, (h, d))
    W1[: min(h, d)] = (g * U.T / sd[:, None])[: min(h, d)]
    return U, sd, W1


def _flat_start(parts, rng: np.random.Generator, jitter: float) -> np.ndarray:
    """The layers as one flat start vector, jittered relative to each weight (restarts differ)."""
    flat = np.concatenate([a.ravel() for a in parts])
    if jitter > 0:
        flat = flat + rng.normal(0.0, jitter, flat.shape) * np.maximum(np.abs(flat), 0.3)
    return flat


class CNLPCA(Component):
    """Circular NLPCA network for one closed curve in 3-D.

    Args:
        hidden: units in the encoding and decoding layers (3 in paper 1).
        weight_decay: L2 penalty on the weights (not biases), in the normalised space; keeps the tiny
            net away from saturated tanh units.
        max_iter: L-BFGS iterations of a fresh fit (per restart).
        warm_iter: L-BFGS iterations of a warm-start fit (``fit(..., warm_start=True)``).
        restarts: fresh fits from different starts (the first from PCA, the others perturbed); the best
            is kept. Small nets fall into local minima often, so more than one pays.
        seed: seed of the perturbations.
        backend: "torch" (float64 tensors) or "numpy" for the training passes; the same arithmetic, numpy
            has less overhead per operation at these sizes.
    """

    params = {"hidden": Number(1, integer=True), "weight_decay": Number(0.0),
              "max_iter": Number(1, integer=True), "warm_iter": Number(1, integer=True),
              "restarts": Number(1, integer=True), "seed": Number(0, integer=True),
              "backend": OneOf("torch", "numpy")}

    def __init__(
        self,
        hidden: int = 3,
        weight_decay: float = 1e-6,
        max_iter: int = 300,
        warm_iter: int = 15,
        restarts: int = 3,
        seed: int = 0,
        backend: str = "torch",
    ):
        self.hidden = hidden
        self.weight_decay = weight_decay
        self.max_iter = max_iter
        self.warm_iter = warm_iter
        self.restarts = restarts
        self.seed = seed
        self.backend = backend

    #: the segment-model kind this net is (hoapexp.segment.models)
    kind = "cycle"
    #: bottleneck units (2: the pair put on the unit circle) and whether they are put on the circle
    _k = 2
    _closed = True

    # ------------------------------------------------------------------ parameters
    def _layout(self, d: int | None = None):
        return _layout(self.hidden, getattr(self, "dim_", 3) if d is None else d, self._k)

    def _unpack(self, flat: torch.Tensor) -> list[torch.Tensor]:
        """Views of the flat parameter vector: W1 (h,d) b1 W2 (k,h) b2 W3 (h,k) b3 W4 (d,h) b4."""
        return [flat[a:b].view(shp) for a, b, shp in self._layout()]

    @property
    def n_params(self) -> int:
        return self._layout()[-1][1]

    def _loss_grad(self, flat_np: np.ndarray, xt) -> tuple[float, np.ndarray]:
        """Loss and gradient at the flat parameters; ``xt`` (d, N) is a torch tensor or a numpy array."""
        if isinstance(xt, torch.Tensor):
            loss, g = _loss_grad(torch.from_numpy(flat_np), xt, self._layout(xt.shape[0]), self.weight_decay,
                                 torch.tanh, torch.sqrt, torch.cat, self._closed)
            return loss, g.numpy()
        return _loss_grad(flat_np, xt, self._layout(xt.shape[0]), self.weight_decay, np.tanh, np.sqrt,
                          np.concatenate, self._closed)

    # ------------------------------------------------------------------ initialisation
    def _pca_init(self, xn: np.ndarray, rng: np.random.Generator, jitter: float) -> np.ndarray:
        """Start on the ellipse of the first two principal axes: theta ~ angle in the PC plane."""
        h, d = self.hidden, xn.shape[1]
        g = 0.5  # gain: tanh units start in their near-linear range
        U, sd, W1 = _principal_encoder(xn, h, g, rng)
        b1 = np.zeros(h)
        W2 = np.zeros((2, h))
        # p (sine) on the second axis, q (cosine) on the first: theta = atan2(p, q) is the PC-plane angle
        W2[0, min(1, h - 1)] = 1.0 / g
        W2[1, 0] = 1.0 / g
        b2 = np.zeros(2)
        W3 = rng.normal(0.0, 0.1, (h, 2))
        W3[0] = [0.0, g]
        if h > 1:
            W3[1] = [g, 0.0]
        b3 = np.zeros(h)
        W4 = rng.normal(0.0, 0.1, (d, h))
        W4[:, 0] = U[:, 0] * np.sqrt(2.0) * sd[0] / g
        if h > 1 and d > 1:
            W4[:, 1] = U[:, 1] * np.sqrt(2.0) * sd[1] / g
        b4 = np.zeros(d)
        return _flat_start((W1, b1, W2, b2, W3, b3, W4, b4), rng, jitter)

    # ------------------------------------------------------------------ fitting
    def _minimise(self, flat0: np.ndarray, xn_t, max_iter: int) -> tuple[np.ndarray, float, int]:
        x, f, nit = lbfgs(lambda p: self._loss_grad(p, xn_t), flat0, max_iter=int(max_iter))
        return np.ascontiguousarray(x), f, nit

    def fit(self, Z: np.ndarray, warm_start: bool = False, max_iter: int | None = None) -> CNLPCA:
        """Learn the curve through Z (N, d) (d = 3 for the papers' latent; any d >= 2 works).

        With ``warm_start=True`` (and a fitted net) training continues from the current weights and the
        current normalisation, for ``warm_iter`` iterations (or ``max_iter``): one increment of Table 1.
        """
        self.check_params()
        Z = _check_z(Z, "CNLPCA.fit input", None)
        if len(Z) < 4:
            raise DataError("CNLPCA.fit input", f"only {len(Z)} points; a curve needs at least 4")
        warm = warm_start and hasattr(self, "params_")
        if warm and Z.shape[1] != self.dim_:
            raise DataError("CNLPCA.fit input", f"{Z.shape[1]}-D points for a net of {self.dim_}-D points")
        if not warm:
            self.dim_ = Z.shape[1]
            self.mean_ = Z.mean(0)
            # one isotropic scale keeps the curve's geometry: radius ~ 1 in the normalised space
            self.scale_ = float(np.sqrt(Z.var(0).sum())) or 1.0
        xn = (Z - self.mean_) / self.scale_
        xn_t = np.ascontiguousarray(xn.T)
        xn_t = torch.from_numpy(xn_t) if self.backend == "torch" else xn_t
        if warm:
            it = self.warm_iter if max_iter is None else max_iter
            self.params_, loss, self.n_iter_ = self._minimise(self.params_, xn_t, it)
        else:
            rng = np.random.default_rng(self.seed)
            it = self.max_iter if max_iter is None else max_iter
            # every start gets a short run; only the best one is trained to the end (most of a fresh
            # fit's cost is the tail of the best start, not the poor starts)
            probe = min(it, max(it // 4, 30)) if self.restarts > 1 else it
            best = None
            for k in range(self.restarts):
                flat0 = self._pca_init(xn, rng, jitter=0.0 if k == 0 else 0.5)
                p, loss, nit = self._minimise(flat0, xn_t, probe)
                if best is None or loss < best[1]:
                    best = (p, loss, nit)
            p, loss, nit = best
            if it > probe:
                p, loss, more = self._minimise(p, xn_t, it - probe)
                nit += more
            self.params_, self.n_iter_ = p, nit
        self.loss_ = loss
        return self

    def set_params_from(self, other: CNLPCA) -> CNLPCA:
        """Copy another fitted net's weights and normalisation (to warm-start a merged net from it)."""
        self.mean_, self.scale_, self.dim_ = other.mean_.copy(), other.scale_, other.dim_
        self.params_ = other.params_.copy()
        return self

    # ------------------------------------------------------------------ the phase-model methods
    def _check_fitted(self) -> None:
        if not hasattr(self, "params_"):
            raise DataError("CNLPCA", "the network is not fitted", "call fit(Z) first")

    def _net(self) -> list[torch.Tensor]:
        return self._unpack(torch.from_numpy(self.params_))

    def _encode(self, z: np.ndarray) -> torch.Tensor:
        self._check_fitted()
        z = _check_z(z, d=self.dim_)
        xt = torch.from_numpy(np.ascontiguousarray(((z - self.mean_) / self.scale_).T))
        W1, b1, W2, b2, *_ = self._net()
        pq0 = torch.addmm(b2[:, None], W2, torch.tanh(torch.addmm(b1[:, None], W1, xt)))
        if not self._closed:
            return pq0
        return pq0 / torch.sqrt(pq0[0] * pq0[0] + pq0[1] * pq0[1] + _EPS_R)

    def _decode(self, pq: torch.Tensor) -> np.ndarray:
        """pq (k, N) (on the unit circle for k = 2) -> (N, d) latent points."""
        *_, W3, b3, W4, b4 = self._net()
        y = torch.addmm(b4[:, None], W4, torch.tanh(torch.addmm(b3[:, None], W3, pq)))
        return y.numpy().T * self.scale_ + self.mean_

    def theta(self, z: np.ndarray) -> np.ndarray:
        """(N, d) latent points -> (N,) phase atan2(p, q) in (-pi, pi]."""
        pq = self._encode(z).numpy()
        return np.arctan2(pq[0], pq[1])

    def z(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phase -> (N, d) points on the learned curve."""
        self._check_fitted()
        th = np.asarray(theta, dtype=np.float64).reshape(-1)
        return self._decode(torch.from_numpy(np.stack([np.sin(th), np.cos(th)], 0)))

    def reconstruct(self, z: np.ndarray) -> np.ndarray:
        """(N, d) -> (N, d): the curve point the net makes of each latent point."""
        return self._decode(self._encode(z))

    def mse(self, z: np.ndarray) -> float:
        """Mean squared reconstruction error over all N*3 entries, in the latent's units."""
        z = _check_z(z, d=self.dim_)
        return float(np.mean((self.reconstruct(z) - z) ** 2))

    def point_errors(self, z: np.ndarray) -> np.ndarray:
        """(N,) squared distance of each point to its reconstruction (summed over the 3 coordinates)."""
        z = _check_z(z, d=self.dim_)
        return ((self.reconstruct(z) - z) ** 2).sum(1)

    # ------------------------------------------------------------------ exact parameter export
    def decoder_params(self) -> list[tuple[np.ndarray, np.ndarray, str]]:
        """The decoder [p, q] = [sin theta, cos theta] (2,) -> z (3,) as layers (W (out, in), b, act).

        z = W2 @ tanh(W1 @ [p, q] + b1) + b2, with the normalisation folded into the last layer.
        """
        self._check_fitted()
        *_, W3, b3, W4, b4 = [t.numpy().copy() for t in self._net()]
        s, mu = self.scale_, self.mean_
        return [(W3, b3, "tanh"), (s * W4, s * b4 + mu, "linear")]

    def encoder_params(self) -> list[tuple[np.ndarray, np.ndarray, str]]:
        """The encoder z (3,) -> [p0, q0] (2,) before the circle: [p, q] = [p0, q0] / |[p0, q0]|."""
        self._check_fitted()
        W1, b1, W2, b2, *_ = [t.numpy().copy() for t in self._net()]
        s, mu = self.scale_, self.mean_
        return [(W1 / s, b1 - W1 @ mu / s, "tanh"), (W2, b2, "linear")]
