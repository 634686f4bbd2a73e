"""Barbic et al. (2004) PCA segmentation: a cut where the error of a fixed-rank PCA starts rising faster.

Barbic, Safonova, Pan, Faloutsos, Hodgins, Pollard, "Segmenting motion capture data into distinct
behaviors", Graphics Interface 2004, section 3.1. For a segment starting at frame s:

1. the rank r is the smallest that keeps ``energy`` (tau = 0.9) of the variance of the first ``window_s``
   (k = 2 s, 240 frames at 120 Hz) frames (scikit-learn's PCA);
2. for each i > s + k, e_i is the squared projection error of frames [s, i) onto their own best rank-r
   affine subspace (the PCA of those frames; it grows about linearly while one behaviour lasts);
3. its derivative d_i = e_i - e_{i-l}, l = ``lag_s`` (0.5 s, 60 frames);
4. a cut at i when d_i > mean + ``k_sigma`` * std (k_sigma = 3) of all earlier d_j of the segment (after
   ``warmup_s`` of them have been seen, so the statistics exist); the segmentation restarts at the cut.

Refitting a PCA at every frame is what the paper does; the same numbers come from running sums of x and
x x^T (the PCA of frames [s, i) is the eigen-decomposition of their scatter matrix), so e_i costs one
d x d eigen-decomposition per frame instead of a fit on i - s frames.
"""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA
from threadpoolctl import threadpool_limits

from hoapexp.params import Number
from hoapexp.segment.base import Segment
from hoapexp.segment.baseline_common import (
    ENERGY,
    RATE,
    SECONDS,
    BaselineSegmenter,
    energy_rank,
    frames,
    segments_from_cuts,
)


class BarbicPCA(BaselineSegmenter):
    """PCA projection-error segmenter (Barbic et al. 2004, section 3.1).

    Args:
        rate_hz: sample rate of Z.
        window_s: the first frames of a segment that fix the rank r (paper: 2 s).
        lag_s: the derivative's lag l (paper: 0.5 s).
        energy: fraction of variance the rank keeps (paper: 0.9).
        k_sigma: threshold in standard deviations of the derivative (paper: 3).
        warmup_s: derivatives seen before the test starts (the paper's i0, "to avoid the initial oscillation
            of the average"; the default is as long as the window, since Barbic et al. assume each behaviour
            lasts that long).
    """

    params = {"rate_hz": RATE, "window_s": SECONDS, "lag_s": SECONDS, "energy": ENERGY,
              "k_sigma": Number(0.0, low_open=True, note="standard deviations"), "warmup_s": SECONDS}

    def __init__(self, rate_hz: float = 120.0, window_s: float = 2.0, lag_s: float = 0.5, energy: float = 0.9,
                 k_sigma: float = 3.0, warmup_s: float = 2.0):
        self.rate_hz = rate_hz
        self.window_s = window_s
        self.lag_s = lag_s
        self.energy = energy
        self.k_sigma = k_sigma
        self.warmup_s = warmup_s

    def _frames(self) -> tuple[int, int, int]:
        """(window, lag, warm-up) in frames."""
        rate = float(self.rate_hz)
        return (frames(self.window_s, rate, "window_s", 2), frames(self.lag_s, rate, "lag_s"),
                frames(self.warmup_s, rate, "warmup_s"))

    def min_samples(self) -> int:
        k, lag, warm = self._frames()
        return k + lag + warm + 1

    def _fit_checked(self, Z: np.ndarray) -> None:
        """Sets ``segments_``, ``actions_``, ``errors_`` (T,) and ``ranks_`` per segment."""
        # hundreds of small PCA fits: one thread each (a thread pool costs more than the fits)
        with threadpool_limits(limits=1):
            self._segment(Z)

    def _segment(self, Z: np.ndarray) -> None:
        k, lag, warm = self._frames()
        X = Z - Z.mean(axis=0)  # centring once keeps the running sums well conditioned
        T, d = X.shape
        cuts: list[int] = []
        ranks: list[int] = []
        errors = np.full(T, np.nan)
        s = 0
        while T - s >= k + lag + warm + 1:
            r = energy_rank(PCA().fit(X[s:s + k]).explained_variance_ratio_, self.energy, max_rank=d - 1)
            ranks.append(r)
            cut = self._first_cut(X, s, r, errors)
            if cut is None:
                break
            cuts.append(cut)
            s = cut
        self.ranks_ = ranks
        self.errors_ = errors
        self.segments_: list[Segment] = segments_from_cuts(cuts, T)
        self.actions_ = [None] * len(self.segments_)

    def _first_cut(self, X: np.ndarray, s: int, r: int, errors: np.ndarray) -> int | None:
        """The cut of the segment starting at s (steps 2-4 of the module doc), or None; fills ``errors``."""
        k, lag, warm = self._frames()
        T = len(X)
        e = np.full(T - s + 1, np.nan)  # e[n]: error of frames [s, s + n)
        ds: list[float] = []
        s1 = X[s:s + k - 1].sum(axis=0)
        s2 = X[s:s + k - 1].T @ X[s:s + k - 1]
        for n in range(k, T - s + 1):
            x = X[s + n - 1]
            s1 = s1 + x
            s2 = s2 + np.outer(x, x)
            e[n] = _rank_r_error(s1, s2, n, r)
            errors[s + n - 1] = e[n]
            if n - lag < k:
                continue
            di = e[n] - e[n - lag]
            if len(ds) >= warm:  # enough history for a stable mean and std
                mu, sd = float(np.mean(ds)), float(np.std(ds))
                if di > mu + self.k_sigma * sd and s + n < T:
                    return s + n
            ds.append(di)
        return None


def _rank_r_error(s1: np.ndarray, s2: np.ndarray, n: int, r: int) -> float:
    """Sum of squared distances of n frames to their best rank-r affine subspace, from sum x and sum x x^T."""
    mu = s1 / n
    scatter = s2 - n * np.outer(mu, mu)
    ev = np.linalg.eigvalsh(scatter)  # ascending
    return float(max(0.0, ev[: len(ev) - r].sum()))
