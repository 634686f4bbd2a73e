"""Kramer's NLPCA auto-encoder in torch: D-h-k-h-D, tanh encoding and decoding layers, linear bottleneck and
output, trained full-batch on the mean squared reconstruction error with weight decay.

Initialisation (why training is reliable): random tanh features of the right scale, then the bottleneck and
output weights by least squares so that the start is already a PCA-like map: the encoder's linear layer
regresses the tanh features onto the first k principal scores, the output layer regresses the decoder's
tanh features of those scores onto X. Training from there never starts worse than a (nonlinear) PCA
and is deterministic for a seed (its own torch.Generator, float64).
"""

from __future__ import annotations

import numpy as np
import torch

from hoapexp.params import Flag, Number
from hoapexp.progress import progress_bar
from hoapexp.reduce.base import Reducer
from hoapexp.reduce.pca import check_X

Layers = list[tuple[np.ndarray, np.ndarray, str]]


class NLPCA(Reducer):
    """Nonlinear PCA reducer (T, D) -> (T, n_components).

    Args:
        hidden: units of the encoding and decoding layers (25 in the papers).
        n_components: bottleneck size (3).
        max_iter: L-BFGS iterations (full batch).
        weight_decay: L2 penalty on the weights (not the biases).
        init_scale: gain of the random first-layer weights (tanh units start mostly unsaturated).
        seed: seeds the initialisation.
        progress: show progress (a bar on a terminal, else one log line: :mod:`hoapexp.progress`).

    Learned: ``W_`` (list of the 8 weight/bias tensors), ``reconstruction_error_`` (MSE in the z-scored
    input space), ``pca_mse_`` (MSE of the linear start), ``n_iter_``, ``loss_curve_``.
    """

    params = {"hidden": Number(1, integer=True), "n_components": Number(1, integer=True),
              "max_iter": Number(1, integer=True), "weight_decay": Number(0.0),
              "init_scale": Number(0.0, low_open=True), "seed": Number(0, integer=True), "progress": Flag()}

    def __init__(self, hidden: int = 25, n_components: int = 3, max_iter: int = 1000,
                 weight_decay: float = 1e-5, init_scale: float = 1.0, seed: int = 0, progress: bool = True):
        self.hidden = hidden
        self.n_components = n_components
        self.max_iter = max_iter
        self.weight_decay = weight_decay
        self.init_scale = init_scale
        self.seed = seed
        self.progress = progress

    # ------------------------------------------------------------------ network
    @staticmethod
    def _enc(W: list[torch.Tensor], X: torch.Tensor) -> torch.Tensor:
        return torch.addmm(W[3], torch.tanh(torch.addmm(W[1], X, W[0].T)), W[2].T)

    @staticmethod
    def _dec(W: list[torch.Tensor], Z: torch.Tensor) -> torch.Tensor:
        return torch.addmm(W[7], torch.tanh(torch.addmm(W[5], Z, W[4].T)), W[6].T)

    def _init(self, X: np.ndarray) -> list[torch.Tensor]:
        g = torch.Generator().manual_seed(int(self.seed))
        T, D = X.shape
        h, k = int(self.hidden), int(self.n_components)
        Xt = torch.from_numpy(X)
        # principal scores of X: the bottleneck's target at the start
        Xc = Xt - Xt.mean(0)
        _, S, Vh = torch.linalg.svd(Xc, full_matrices=False)
        scores = Xc @ Vh[:k].T
        W1 = torch.randn(h, D, generator=g, dtype=torch.float64) * (self.init_scale / np.sqrt(D))
        b1 = torch.randn(h, generator=g, dtype=torch.float64) * 0.1
        H1 = torch.tanh(Xt @ W1.T + b1)
        W2, b2 = _ridge(H1, scores, 1e-6)
        Z = H1 @ W2.T + b2
        zs = Z.std(0).clamp_min(1e-12)
        W3 = torch.randn(h, k, generator=g, dtype=torch.float64) * (self.init_scale / np.sqrt(k)) / zs
        b3 = torch.randn(h, generator=g, dtype=torch.float64) * 0.1
        H2 = torch.tanh(Z @ W3.T + b3)
        W4, b4 = _ridge(H2, Xt, 1e-6)
        return [W1, b1, W2, b2, W3, b3, W4, b4]

    def _loss(self, W: list[torch.Tensor], X: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mse = ((self._dec(W, self._enc(W, X)) - X) ** 2).mean()
        wd = sum((W[i] ** 2).sum() for i in (0, 2, 4, 6))
        return mse + self.weight_decay * wd, mse

    # ------------------------------------------------------------------ fit / transform
    def fit(self, X: np.ndarray) -> NLPCA:
        """Train on X (T, D) (z-scored joint angles)."""
        self.check_params()
        X = check_X(X, "NLPCA input", 4)
        self.check_components(X.shape[1])
        self.n_features_in_ = X.shape[1]
        Xt = torch.from_numpy(np.ascontiguousarray(X))
        W = [w.clone().requires_grad_(True) for w in self._init(X)]
        with torch.no_grad():
            self.init_mse_ = float(self._loss(W, Xt)[1])
        chunk = 20  # L-BFGS iterations between progress updates
        opt = torch.optim.LBFGS(W, lr=1.0, max_iter=chunk, history_size=20, line_search_fn="strong_wolfe",
                                tolerance_grad=1e-10, tolerance_change=1e-14)

        def closure():
            opt.zero_grad()
            loss, _ = self._loss(W, Xt)
            loss.backward()
            return loss

        self.loss_curve_ = []
        n_chunks = int(np.ceil(self.max_iter / chunk))
        with progress_bar(total=n_chunks * chunk, desc="nlpca", unit="it", progress=self.progress) as bar:
            for _ in range(n_chunks):
                before = opt.state[opt._params[0]].get("n_iter", 0)
                loss = float(opt.step(closure).detach())
                done = opt.state[opt._params[0]].get("n_iter", 0) - before
                self.loss_curve_.append(loss)
                bar.update(chunk)
                bar.set_postfix(loss=f"{loss:.4g}")
                if done < chunk:  # converged inside the chunk
                    break
        self.n_iter_ = int(opt.state[opt._params[0]].get("n_iter", 0))
        self.W_ = [w.detach().clone() for w in W]
        with torch.no_grad():
            self.reconstruction_error_ = float(self._loss(self.W_, Xt)[1])
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """(T, D) -> (T, n_components)."""
        X = check_X(X, "NLPCA transform input", 1)
        with torch.no_grad():
            return self._enc(self.W_, torch.from_numpy(np.ascontiguousarray(X))).numpy().copy()

    def inverse_transform(self, Z: np.ndarray) -> np.ndarray:
        """(T, n_components) -> (T, D)."""
        Z = check_X(Z, "NLPCA inverse_transform input", 1)
        with torch.no_grad():
            return self._dec(self.W_, torch.from_numpy(np.ascontiguousarray(Z))).numpy().copy()

    def encoder_params(self) -> Layers:
        """x (D,) -> z (k,): z = W2 @ tanh(W1 @ x + b1) + b2."""
        w = [t.numpy().copy() for t in self.W_]
        return [(w[0], w[1], "tanh"), (w[2], w[3], "linear")]

    def decoder_params(self) -> Layers:
        """z (k,) -> x (D,) z-scored: x = W2 @ tanh(W1 @ z + b1) + b2."""
        w = [t.numpy().copy() for t in self.W_]
        return [(w[4], w[5], "tanh"), (w[6], w[7], "linear")]


def _ridge(H: torch.Tensor, Y: torch.Tensor, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """W (out, in), b (out,) minimising |H W^T + b - Y|^2 + lam |W|^2 (centred least squares)."""
    hm, ym = H.mean(0), Y.mean(0)
    Hc, Yc = H - hm, Y - ym
    A = Hc.T @ Hc + lam * len(H) * torch.eye(H.shape[1], dtype=H.dtype)
    W = torch.linalg.solve(A, Hc.T @ Yc).T
    return W, ym - hm @ W.T
