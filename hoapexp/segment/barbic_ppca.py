"""Barbic et al. (2004) PPCA segmentation: cuts at the peaks of the Mahalanobis distance of what comes next.

Barbic et al., Graphics Interface 2004, section 3.2. For a segment starting at frame s and K frames into it:

1. fit a probabilistic PCA Gaussian to frames [s, s + K) (scikit-learn's PCA with r components, r from the
   energy rule on the first K frames of the segment, tau = 0.95 for PPCA; the discarded variance is PPCA's
   isotropic noise);
2. H(K) = mean over the next ``window_s`` frames (paper: T = 150) of their Mahalanobis distance
   (x - mean)^T C^-1 (x - mean) under that Gaussian;
3. K grows by ``step_s`` (paper: Delta = 10 frames) from ``initial_s`` (paper: K = T);
4. while one behaviour lasts, H stays low; as the window enters the next behaviour H rises, and once K
   passes the change the Gaussian starts to include it and H falls: a cut at the peak. A peak counts when H
   rose at least ``peak_rise`` (paper: R = 15) above the lowest value before it and then fell ``peak_rise``
   below it again (hysteresis, so noise makes no peaks); the segmentation restarts at the cut.

``peak_rise`` is in the units of H (a squared Mahalanobis distance, about d for points that fit); the paper's
R = 15 was for its 56-dimensional quaternion data.
"""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA
from threadpoolctl import threadpool_limits

from hoapexp.params import Number
from hoapexp.segment import baseline_common as common
from hoapexp.segment.base import Segment

#: the PPCA noise variance is kept above this fraction of the total variance (a flat direction would
#: otherwise make C singular)
_NOISE_FLOOR = 1e-6


class BarbicPPCA(common.BaselineSegmenter):
    """Probabilistic-PCA Mahalanobis-peak segmenter (Barbic et al. 2004, section 3.2).

    Args:
        rate_hz: sample rate of Z.
        window_s: the look-ahead window T whose mean distance is H (paper: 150 frames = 1.25 s at 120 Hz).
        step_s: the increment Delta of K (paper: 10 frames).
        initial_s: K at the start of a segment (paper: K = T).
        energy: variance kept by the r principal components (0.95 for PPCA).
        peak_rise: R, the rise and fall that make a peak (paper: 15).
    """

    params = {"rate_hz": common.RATE, "window_s": common.SECONDS, "step_s": common.SECONDS,
              "initial_s": common.SECONDS, "energy": common.ENERGY,
              "peak_rise": Number(0.0, low_open=True, note="a squared Mahalanobis distance")}

    def __init__(self, rate_hz: float = 120.0, window_s: float = 1.25, step_s: float = 1.0 / 12.0,
                 initial_s: float = 1.25, energy: float = 0.95, peak_rise: float = 15.0):
        self.rate_hz = rate_hz
        self.window_s = window_s
        self.step_s = step_s
        self.initial_s = initial_s
        self.energy = energy
        self.peak_rise = peak_rise

    def _frames(self) -> tuple[int, int, int]:
        """(window, step, initial K) in frames."""
        rate = float(self.rate_hz)
        return (common.frames(self.window_s, rate, "window_s", 2), common.frames(self.step_s, rate, "step_s"),
                common.frames(self.initial_s, rate, "initial_s", 2))

    def min_samples(self) -> int:
        win, step, k0 = self._frames()
        return k0 + win + 2 * step

    def _fit_checked(self, Z: np.ndarray) -> None:
        """Sets ``segments_``, ``actions_`` and ``distance_`` ((K, H) pairs per segment)."""
        # hundreds of small PCA fits: one thread each (a thread pool costs more than the fits)
        with threadpool_limits(limits=1):
            self._segment(Z)

    def _segment(self, Z: np.ndarray) -> None:
        win, step, k0 = self._frames()
        T, d = Z.shape
        cuts: list[int] = []
        curves: list[tuple[np.ndarray, np.ndarray]] = []
        s = 0
        while T - s >= k0 + win + 2 * step:
            r = common.energy_rank(PCA().fit(Z[s:s + k0]).explained_variance_ratio_, self.energy,
                                   max_rank=d - 1)
            cut, Ks, Hs = self._peak(Z, s, r)
            curves.append((np.asarray(Ks), np.asarray(Hs)))
            if cut is None or cut >= T or cut <= s:
                break
            cuts.append(cut)
            s = cut
        self.distance_ = curves
        self.segments_: list[Segment] = common.segments_from_cuts(cuts, T)
        self.actions_ = [None] * len(self.segments_)

    def _peak(self, Z: np.ndarray, s: int, r: int) -> tuple[int | None, list[int], list[float]]:
        """The cut of the segment starting at s (steps 2-4 of the module doc) or None, and its (K, H)."""
        win, step, k0 = self._frames()
        rise = float(self.peak_rise)
        Ks, Hs = [], []
        valley, peak, peak_at = np.inf, -np.inf, None
        for K in range(k0, len(Z) - s - win + 1, step):
            H = _mean_mahalanobis(Z[s:s + K], Z[s + K:s + K + win], r)
            Ks.append(s + K)
            Hs.append(H)
            if peak_at is None:
                valley = min(valley, H)
                if H - valley >= rise:
                    peak, peak_at = H, s + K
            elif H > peak:
                peak, peak_at = H, s + K
            elif peak - H >= rise:
                return peak_at, Ks, Hs
        return None, Ks, Hs


def _mean_mahalanobis(fit_part: np.ndarray, test_part: np.ndarray, r: int) -> float:
    """Mean squared Mahalanobis distance of ``test_part`` (N, d) under the rank-r PPCA of ``fit_part``."""
    pca = PCA(n_components=r, svd_solver="covariance_eigh").fit(fit_part)  # fast for tall data
    floor = _NOISE_FLOOR * max(float(fit_part.var(axis=0).sum()), 1e-300)
    pca.noise_variance_ = max(float(pca.noise_variance_), floor)
    P = pca.get_precision()  # (W W^T + sigma^2 I)^-1, PPCA's covariance (Tipping and Bishop)
    D = test_part - pca.mean_
    return float(np.mean(np.einsum("ij,jk,ik->i", D, P, D)))
