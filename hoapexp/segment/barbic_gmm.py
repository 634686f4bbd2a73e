"""Barbic et al. (2004) GMM segmentation: cluster the frames, cut where the cluster changes.

Barbic et al., Graphics Interface 2004, section 3.3: frames of one behaviour form one cluster; fit a Gaussian
mixture to all frames (after PCA to the dimensions that keep 0.9 of the variance), give each frame its most
likely component, and cut where consecutive frames change component. The cluster ids are the actions, so a
behaviour that comes back gets its action id back.

Frame-wise labels flicker where clusters touch; the paper leaves this open. Here runs shorter than
``min_segment_s`` are given to the neighbour run they resemble more (the longer one on a tie), shortest
first, so no segment is shorter than that (a documented choice, not the paper's).
``n_components=None`` picks the number of components by BIC over 2..``max_components``.
"""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from hoapexp.params import Number, OneOf
from hoapexp.segment.base import Segment, merge_adjacent
from hoapexp.segment.baseline_common import ENERGY, RATE, SECONDS, BaselineSegmenter, energy_rank, frames


class BarbicGMM(BaselineSegmenter):
    """Gaussian-mixture frame clustering segmenter (Barbic et al. 2004, section 3.3).

    Args:
        rate_hz: sample rate of Z.
        n_components: mixture components (the number of distinct actions at most); None: chosen by BIC.
        max_components: the largest number BIC may choose.
        energy: variance kept by the PCA before clustering (0.9; 1.0 keeps every dimension).
        covariance_type: scikit-learn's GaussianMixture covariance type.
        min_segment_s: runs shorter than this are merged into a neighbour.
        n_init: EM restarts.
        seed: random state of EM.
    """

    params = {"rate_hz": RATE, "n_components": Number(1, integer=True, none="chosen by BIC"),
              "max_components": Number(2, integer=True), "energy": ENERGY,
              "covariance_type": OneOf("full", "tied", "diag", "spherical"), "min_segment_s": SECONDS,
              "n_init": Number(1, integer=True), "seed": Number(0, integer=True)}

    def __init__(self, rate_hz: float = 120.0, n_components: int | None = None, max_components: int = 8,
                 energy: float = 0.9, covariance_type: str = "full", min_segment_s: float = 1.0,
                 n_init: int = 3, seed: int = 0):
        self.rate_hz = rate_hz
        self.n_components = n_components
        self.max_components = max_components
        self.energy = energy
        self.covariance_type = covariance_type
        self.min_segment_s = min_segment_s
        self.n_init = n_init
        self.seed = seed

    def min_samples(self) -> int:
        return 2 * frames(self.min_segment_s, float(self.rate_hz), "min_segment_s")

    def _fit_checked(self, Z: np.ndarray) -> None:
        """Sets ``segments_``, ``actions_`` (None per cluster) and ``frame_clusters_`` (T,)."""
        min_len = frames(self.min_segment_s, float(self.rate_hz), "min_segment_s")
        pca = PCA().fit(Z)
        r = energy_rank(pca.explained_variance_ratio_, self.energy) if self.energy < 1 else Z.shape[1]
        Y = pca.transform(Z)[:, :r]
        best = self._mixture(Y)
        lab = best.predict(Y)
        runs = _smooth_runs(lab, best.predict_proba(Y), min_len)
        # renumber clusters in order of first appearance, so action ids read left to right
        order: list[int] = []
        for _, _, c in runs:
            if c not in order:
                order.append(c)
        segs = merge_adjacent([Segment(a, b, order.index(c)) for a, b, c in runs])
        self.n_components_ = int(best.n_components)
        self.rank_ = r
        self.frame_clusters_ = lab
        self.segments_: list[Segment] = segs
        self.actions_ = [None] * len(order)

    def _mixture(self, Y: np.ndarray) -> GaussianMixture:
        """The fitted mixture: ``n_components`` of them, or the lowest BIC over 2..``max_components``."""
        candidates = ([int(self.n_components)] if self.n_components is not None
                      else list(range(2, max(2, int(self.max_components)) + 1)))
        best, best_bic = None, np.inf
        for k in candidates:
            gm = GaussianMixture(k, covariance_type=self.covariance_type, n_init=self.n_init,
                                 random_state=self.seed, reg_covar=1e-6 * float(Y.var(axis=0).sum()) + 1e-9)
            # EM on (T, r) data of a few dimensions: one thread (a thread pool costs more than the work)
            with threadpool_limits(limits=1):
                gm.fit(Y)
            bic = gm.bic(Y) if len(candidates) > 1 else 0.0
            if bic < best_bic:
                best, best_bic = gm, bic
        assert best is not None
        return best


def _smooth_runs(lab: np.ndarray, proba: np.ndarray, min_len: int) -> list[tuple[int, int, int]]:
    """Runs (start, end, cluster) of ``lab`` with every run shorter than ``min_len`` merged into a neighbour.

    The shortest run goes first; it joins the neighbour whose cluster its frames find more likely.
    """
    cut = np.flatnonzero(np.diff(lab) != 0) + 1
    runs = [[int(a), int(b), int(lab[a])] for a, b in zip(np.r_[0, cut], np.r_[cut, len(lab)], strict=True)]
    while len(runs) > 1:
        i = min(range(len(runs)), key=lambda j: runs[j][1] - runs[j][0])
        a, b, _ = runs[i]
        if b - a >= min_len:
            break
        left = runs[i - 1] if i > 0 else None
        right = runs[i + 1] if i + 1 < len(runs) else None
        score = {}
        for nb in (left, right):
            if nb is not None:
                score[id(nb)] = (float(proba[a:b, nb[2]].sum()), nb[1] - nb[0])
        target = max((nb for nb in (left, right) if nb is not None), key=lambda nb: score[id(nb)])
        if target is left:
            left[1] = b
        else:
            right[0] = a
        del runs[i]
        # neighbours with the same cluster become one run
        merged: list[list[int]] = []
        for r in runs:
            if merged and merged[-1][2] == r[2]:
                merged[-1][1] = r[1]
            else:
                merged.append(r)
        runs = merged
    return [(a, b, c) for a, b, c in runs]
