"""The three models a segment can choose from, and the criterion that chooses.

- ``cycle``: a closed curve, the circular CNLPCA net of paper 1 (:class:`~hoapexp.segment.cnlpca.CNLPCA`):
  a repeated motion (walking, side-stepping, arm circles).
- ``stroke``: an open curve, Kramer's NLPCA with a one-unit linear bottleneck (:class:`OpenCurve`): a motion
  that goes somewhere and does not come back the same way (a reach, a kick, standing up).
- ``still``: one posture and its noise (:class:`StillPosture`): standing, a pause.

Each answers ``reconstruct`` (the model's point for each latent point), ``mse`` and ``point_errors`` the same
way, so a segment's models are compared on equal terms. :func:`fit_segment_model` fits each kind to every
other point of the segment and keeps the one with the lowest Bayesian information criterion on the points
in between,

    BIC = n d log(mse + noise_var) + k log(n),

n points of dimension d, k parameters (a net's weights, a posture's d coordinates). Scoring on points the
model was not fitted to matters for curves: a curve through a cloud of pure noise absorbs part of its
variance (each point finds its own place along the curve), which held-out points do not repay.
``noise_var`` (the recording's noise level per coordinate) keeps a model from being credited for fitting
below the noise: errors that small are indistinguishable.
"""

from __future__ import annotations

import numpy as np
import torch

from hoapexp.errors import DataError
from hoapexp.segment.cnlpca import CNLPCA, _check_z, _flat_start, _principal_encoder

KINDS = ("cycle", "stroke", "still")


class OpenCurve(CNLPCA):
    """An open curve through latent points: a d-h-1-h-d NLPCA net (tanh layers, linear bottleneck).

    Same training as :class:`CNLPCA` (hand-written gradients, full-batch L-BFGS, restarts, warm starts); the
    bottleneck is one linear unit s instead of a pair on the unit circle. ``theta`` maps s over the range the
    training points used onto [-pi, pi], so a stroke is a :class:`~hoapexp.segment.base.PhaseModel` too (its
    phase runs once from one end to the other; it does not wrap).
    """

    kind = "stroke"
    _k = 1
    _closed = False

    def _pca_init(self, xn: np.ndarray, rng: np.random.Generator, jitter: float) -> np.ndarray:
        """Start on the first principal axis: s ~ the first principal score."""
        h, d = self.hidden, xn.shape[1]
        g = 0.5
        U, sd, W1 = _principal_encoder(xn, h, g, rng)
        b1 = np.zeros(h)
        W2 = np.zeros((1, h))
        W2[0, 0] = 1.0 / g
        b2 = np.zeros(1)
        W3 = rng.normal(0.0, 0.1, (h, 1))
        W3[0, 0] = g
        b3 = np.zeros(h)
        W4 = rng.normal(0.0, 0.1, (d, h))
        W4[:, 0] = U[:, 0] * sd[0] / g
        b4 = np.zeros(d)
        return _flat_start((W1, b1, W2, b2, W3, b3, W4, b4), rng, jitter)

    def fit(self, Z: np.ndarray, warm_start: bool = False, max_iter: int | None = None) -> OpenCurve:
        super().fit(Z, warm_start=warm_start, max_iter=max_iter)
        s = self._encode(_check_z(Z, d=self.dim_)).numpy()[0]
        self.s_range_ = (float(s.min()), float(s.max()) if s.max() > s.min() else float(s.min()) + 1e-9)
        return self

    def theta(self, z: np.ndarray) -> np.ndarray:
        """(N, d) -> (N,) the position along the curve, its training range mapped onto [-pi, pi]."""
        s = self._encode(z).numpy()[0]
        lo, hi = self.s_range_
        return np.clip(2.0 * (s - lo) / (hi - lo) - 1.0, -1.0, 1.0) * np.pi

    def z(self, theta: np.ndarray) -> np.ndarray:
        """(N,) position in [-pi, pi] -> (N, d) points on the curve."""
        self._check_fitted()
        lo, hi = self.s_range_
        th = np.clip(np.asarray(theta, dtype=np.float64).reshape(-1), -np.pi, np.pi)
        s = lo + (th / np.pi + 1.0) * 0.5 * (hi - lo)
        return self._decode(torch.from_numpy(s[None, :]))


class StillPosture:
    """One posture: the mean of the points (k = d parameters). ``theta`` is 0 everywhere."""

    kind = "still"

    def fit(self, Z: np.ndarray) -> StillPosture:
        Z = _check_z(Z, "StillPosture.fit input", None)
        self.dim_ = Z.shape[1]
        self.mean_ = Z.mean(0)
        return self

    @property
    def n_params(self) -> int:
        return int(getattr(self, "dim_", 3))

    def _check(self, z: np.ndarray) -> np.ndarray:
        if not hasattr(self, "mean_"):
            raise DataError("StillPosture", "the model is not fitted", "call fit(Z) first")
        return _check_z(z, d=self.dim_)

    def reconstruct(self, z: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.mean_, self._check(z).shape).copy()

    def theta(self, z: np.ndarray) -> np.ndarray:
        return np.zeros(len(self._check(z)))

    def z(self, theta: np.ndarray) -> np.ndarray:
        return np.tile(self.mean_, (len(np.asarray(theta).reshape(-1)), 1))

    def mse(self, z: np.ndarray) -> float:
        z = self._check(z)
        return float(np.mean((z - self.mean_) ** 2))

    def point_errors(self, z: np.ndarray) -> np.ndarray:
        return ((self._check(z) - self.mean_) ** 2).sum(1)



def bic(model, Z: np.ndarray, noise_var: float) -> float:
    """n d log(mse + noise_var) + k log(n) of ``model`` on Z (n, d), k its parameters."""
    n, d = Z.shape
    return float(n * d * np.log(model.mse(Z) + noise_var) + model.n_params * np.log(n))


def _make(kind: str, make_cycle, make_stroke):
    return StillPosture() if kind == "still" else make_stroke() if kind == "stroke" else make_cycle()


def fit_segment_model(Z: np.ndarray, noise_var: float, make_cycle, make_stroke, kinds=KINDS,
                      max_points: int = 400):
    """The model of the best kind for Z (n, d) and {kind: BIC} (module doc).

    Each kind is fitted to every other point (at most ``max_points`` spread evenly) and scored on the points
    between them, so that a curve gets no credit for the noise it learned; the chosen kind is then fitted
    to all the points. ``make_cycle()`` / ``make_stroke()`` build unfitted nets.
    """
    Z = np.asarray(Z, float)
    train = Z if len(Z) <= max_points else Z[np.linspace(0, len(Z) - 1, max_points).round().astype(int)]
    fit_half, test_half = (train[0::2], train[1::2]) if len(train) >= 8 else (train, train)
    scores = {kind: bic(_make(kind, make_cycle, make_stroke).fit(fit_half), test_half, noise_var)
              for kind in kinds}
    best = min(scores, key=scores.get)
    return _make(best, make_cycle, make_stroke).fit(train), scores
