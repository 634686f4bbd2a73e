"""Peers run on the channels, the way their own users run them: not on the project's latent.

The input is a recording's channels as its preset prepares them (motion capture: the joint angles less the
root, in radians; robot sessions: the 20 motion joints), z-scored per channel and taken on a 30 Hz grid
(the sample nearest each 1/30 s). Every setting below is fixed once for every recording.

- :func:`kernel_cpd`: ruptures' KernelCPD, rbf kernel (its width by ruptures' median heuristic), penalised
  search with ``pen`` 10, ruptures' other defaults (``min_size`` 2 samples).
- :func:`hmm`: hmmlearn's GaussianHMM (full covariances, 100 EM iterations, k-means start, seed fixed) on
  the first 8 principal components of the z-scored channels (all of them when there are fewer), the
  number of states chosen by BIC over 2-12, states decoded by Viterbi, runs shorter than 1 s given to the
  longer neighbour (the shortest first) so that the state sequence does not flicker. Its states are its
  actions, so frame accuracy and ARI score it as well as its cuts.
- :func:`channels_z` is what ClaSP (``claspy_peer.py``) is given for its run on the channels.

Every result is in frames of the recording's own rate.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np

GRID_HZ = 30.0
KCPD_PEN = 10.0
HMM_DIMS = 8
HMM_STATES = tuple(range(2, 13))
HMM_MIN_S = 1.0


def channels_z(X: np.ndarray) -> np.ndarray:
    """(T, d) channels -> each z-scored (a constant channel left at zero)."""
    X = np.asarray(X, float)
    if X.ndim != 2 or len(X) < 2:
        raise ValueError(f"channels: expected a (frames, channels) array, got shape {X.shape}")
    sd = X.std(axis=0)
    return (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0)


def grid(n_frames: int, rate_hz: float, grid_hz: float = GRID_HZ) -> np.ndarray:
    """Frame indices nearest each 1/grid_hz s (strictly increasing; every frame when the rate is lower)."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"channels: rate {rate_hz!r} Hz is not a positive rate")
    if rate_hz <= grid_hz:
        return np.arange(n_frames)
    n = int(np.ceil(n_frames * grid_hz / rate_hz))
    idx = np.round(np.arange(n) * rate_hz / grid_hz).astype(int)
    return np.unique(np.clip(idx, 0, n_frames - 1))


def _to_frames(bounds: list[int], idx: np.ndarray, n_frames: int) -> list[int]:
    """Boundaries between grid samples (sample k starts a new segment) -> frames of the original rate."""
    return sorted({int(idx[b]) for b in bounds if 0 < b < len(idx) and 0 < idx[b] < n_frames})


def kernel_cpd(X: np.ndarray, rate_hz: float, pen: float = KCPD_PEN) -> list[int]:
    """ruptures.KernelCPD(kernel="rbf").fit(grid samples).predict(pen=pen): the cuts, in frames."""
    import ruptures as rpt

    Xz = channels_z(X)
    idx = grid(len(Xz), rate_hz)
    bk = rpt.KernelCPD(kernel="rbf").fit(Xz[idx]).predict(pen=pen)
    return _to_frames(list(bk[:-1]), idx, len(Xz))


def min_duration(states: np.ndarray, min_len: int) -> list[tuple[int, int, int]]:
    """(start, end, state) runs of ``states`` with every run shorter than ``min_len`` samples relabelled as
    its longer neighbour, the shortest run first, until none is left (or one run covers everything)."""
    s = np.asarray(states, int)
    change = np.flatnonzero(np.diff(s)) + 1
    starts = [0, *change.tolist()]
    ends = [*change.tolist(), len(s)]
    runs = [[a, b, int(s[a])] for a, b in zip(starts, ends, strict=True)]
    while len(runs) > 1:
        lengths = [b - a for a, b, _ in runs]
        i = int(np.argmin(lengths))
        if lengths[i] >= min_len:
            break
        left = lengths[i - 1] if i > 0 else -1
        right = lengths[i + 1] if i + 1 < len(runs) else -1
        runs[i][2] = runs[i - 1][2] if left >= right else runs[i + 1][2]
        merged = [runs[0]]
        for r in runs[1:]:
            if r[2] == merged[-1][2]:
                merged[-1][1] = r[1]
            else:
                merged.append(r)
        runs = merged
    return [(a, b, st) for a, b, st in runs]


def hmm(X: np.ndarray, rate_hz: float, seed: int = 0, states: tuple[int, ...] = HMM_STATES,
        dims: int = HMM_DIMS, min_s: float = HMM_MIN_S) -> dict:
    """The GaussianHMM peer: {"segments": [(start, end, action)] in frames, "n_states": the BIC choice,
    "bic": {n: BIC or the fit's error}}."""
    from hmmlearn.hmm import GaussianHMM
    from sklearn.decomposition import PCA
    from threadpoolctl import threadpool_limits

    logging.getLogger("hmmlearn").setLevel(logging.ERROR)  # its per-fit "not converging" notes
    Xz = channels_z(X)
    idx = grid(len(Xz), rate_hz)
    Y = Xz[idx]
    Y = PCA(n_components=min(dims, Y.shape[1]), random_state=seed).fit_transform(Y)
    bic: dict[int, float | str] = {}
    best = None
    for k in states:
        model = GaussianHMM(n_components=k, covariance_type="full", n_iter=100, random_state=seed)
        try:
            with warnings.catch_warnings(), threadpool_limits(1):
                warnings.simplefilter("ignore")
                model.fit(Y)
                b = float(model.bic(Y))
        except (ValueError, np.linalg.LinAlgError) as exc:  # too many states for these samples
            bic[k] = f"{type(exc).__name__}: {exc}".splitlines()[0]
            continue
        bic[k] = b
        if np.isfinite(b) and (best is None or b < best[0]):
            best = (b, k, model)
    if best is None:
        raise ValueError(f"hmm: no number of states in {states[0]}-{states[-1]} could be fitted")
    runs = min_duration(best[2].predict(Y), max(1, int(round(min_s * min(rate_hz, GRID_HZ)))))
    ids: dict[int, int] = {}
    segs = []
    for a, b, st in runs:
        start = 0 if a == 0 else int(idx[a])
        end = len(Xz) if b == len(idx) else int(idx[b])
        segs.append((start, end, ids.setdefault(st, len(ids))))
    return {"segments": segs, "n_states": best[1], "bic": bic}
