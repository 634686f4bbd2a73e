"""Baseline segmenters (Barbic et al. PCA / PPCA / GMM, ruptures KernelCPD) on data with known cuts."""

from __future__ import annotations

import numpy as np
import pytest
import ruptures as rpt
import ruptures.metrics
from sklearn.decomposition import PCA

from hoapexp.errors import ConfigError, DataError
from hoapexp.segment.barbic_gmm import BarbicGMM
from hoapexp.segment.barbic_pca import BarbicPCA
from hoapexp.segment.barbic_ppca import BarbicPPCA
from hoapexp.segment.base import bkps, check_segments
from hoapexp.segment.kernel_cpd import KernelCPD

RATE = 30.0
MARGIN = int(0.5 * RATE) + 1  # 0.5 s, inclusive


def switching_curves(seed: int, order=(0, 1, 2, 3), secs=(10, 8, 12, 9), noise: float = 0.02):
    """Noisy closed 3-D curves, one per behaviour (same index, same curve), each in its own plane and place.

    Returns Z (T, 3), the true breakpoints (ruptures format) and the behaviour of each stretch.
    """
    rng = np.random.default_rng(seed)
    n_beh = max(order) + 1
    rots = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n_beh)]
    periods = rng.uniform(0.8, 1.2, n_beh) * RATE
    parts, cuts = [], []
    for k, s in zip(order, secs, strict=True):
        n = int(s * RATE)
        c = 1.5 * np.array([np.cos(2 * np.pi * k / n_beh), np.sin(2 * np.pi * k / n_beh), (-1) ** k * 0.5])
        ph = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(n) / periods[k]
        loc = np.stack([np.cos(ph), 0.6 * np.sin(ph), 0.1 * np.sin(2 * ph)], 1)
        parts.append(c + loc @ rots[k].T)
        cuts.append(sum(len(p) for p in parts))
    Z = np.concatenate(parts) + rng.normal(0, noise, (cuts[-1], 3))
    return Z, cuts, list(order)


def _pr(seg, truth):
    check_segments(seg.segments_, truth[-1])
    return rpt.metrics.precision_recall(truth, bkps(seg.segments_), margin=MARGIN)


ALL = [BarbicPCA, BarbicPPCA, lambda **kw: BarbicGMM(n_components=4, **kw), KernelCPD]


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("make", ALL, ids=["pca", "ppca", "gmm", "kcpd"])
def test_switching_curves_cuts_found(make, seed):
    Z, truth, _ = switching_curves(seed)
    seg = make(rate_hz=RATE).fit(Z)
    assert _pr(seg, truth) == (1.0, 1.0), bkps(seg.segments_)
    assert len(seg.actions_) == len({s.action for s in seg.segments_})
    assert all(a is None for a in seg.actions_)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("make", [BarbicPPCA, BarbicGMM, KernelCPD], ids=["ppca", "gmm-bic", "kcpd"])
def test_piecewise_constant_cuts_found(make, seed):
    # Barbic's PCA is left out: on 3-D isotropic noise the refitted rank-2 plane absorbs a mean shift.
    # GMM chooses its number of clusters by BIC here (two stretches may share a level)
    sig, truth = rpt.pw_constant(900, 3, 3, noise_std=0.5, delta=(1, 3), seed=seed)
    seg = make(rate_hz=RATE).fit(sig)
    assert _pr(seg, truth) == (1.0, 1.0), bkps(seg.segments_)


def test_pca_running_error_is_the_refit_pca_error():
    Z, _, _ = switching_curves(0)
    seg = BarbicPCA(rate_hz=RATE).fit(Z)
    r = seg.ranks_[0]
    for n in (60, 150, 280):
        X = Z[:n]
        p = PCA(n_components=r).fit(X)
        resid = float(np.sum((X - p.inverse_transform(p.transform(X))) ** 2))
        assert seg.errors_[n - 1] == pytest.approx(resid, rel=1e-6)


def test_gmm_gives_a_returning_behaviour_its_action_back():
    Z, truth, order = switching_curves(3, order=(0, 1, 0, 2), secs=(10, 9, 10, 9))
    seg = BarbicGMM(rate_hz=RATE, n_components=3).fit(Z)
    assert _pr(seg, truth) == (1.0, 1.0)
    acts = [s.action for s in seg.segments_]
    assert acts[0] == acts[2] and len(set(acts)) == 3 and len(seg.actions_) == 3


def test_gmm_bic_chooses_the_number_of_clusters():
    sig, truth = rpt.pw_constant(900, 3, 3, noise_std=0.3, delta=(2, 4), seed=0)
    seg = BarbicGMM(rate_hz=RATE, max_components=6).fit(sig)
    assert seg.n_components_ == 4
    assert _pr(seg, truth) == (1.0, 1.0)


def test_kernel_cpd_with_known_number_of_cuts():
    Z, truth, _ = switching_curves(2)
    seg = KernelCPD(rate_hz=RATE, n_bkps=3).fit(Z)
    assert seg.penalty_ is None and len(seg.segments_) == 4
    assert _pr(seg, truth) == (1.0, 1.0)


@pytest.mark.parametrize("make", ALL, ids=["pca", "ppca", "gmm", "kcpd"])
def test_too_short_input_raises(make):
    seg = make(rate_hz=RATE)
    with pytest.raises(DataError, match=r"input: too short to segment: 20 samples \(0.67 s\), at least \d+"):
        seg.fit(np.random.default_rng(0).normal(size=(20, 3)))


@pytest.mark.parametrize("make", ALL, ids=["pca", "ppca", "gmm", "kcpd"])
def test_bad_values_raise(make):
    Z, _, _ = switching_curves(0)
    Z[100, 1] = np.nan
    with pytest.raises(DataError, match=r"1 NaN or infinite values \(first at sample 100, dim 1\)"):
        make(rate_hz=RATE).fit(Z)
    with pytest.raises(ConfigError, match="rate_hz"):
        make(rate_hz=0.0).fit(Z)


def test_single_behaviour_gives_one_segment():
    Z, truth, _ = switching_curves(0, order=(0,), secs=(20,))
    for seg in (BarbicPPCA(rate_hz=RATE), KernelCPD(rate_hz=RATE)):
        assert len(seg.fit(Z).segments_) == 1, type(seg).__name__
