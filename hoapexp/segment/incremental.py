"""Incremental CNLPCA segmentation (paper 1, Table 1) and network redundancy minimisation (Table 2).

Table 1: a CNLPCA net starts on the first ``n_init`` points (1.5-2 cycles, from an estimate of the cycle
length); the next ``n`` points are assigned, the net trains on its whole segment, warm-started from its
current weights, and the points are kept while ``MSE_new < (1 + alpha) * MSE_old + floor``. Otherwise they
are rejected: the segment closes (its net goes back to the weights before the rejected points) and a new net
starts on them. ``floor`` is an absolute MSE near the noise level: a fresh net on a short arc has a tiny MSE,
and the floor keeps the relative test from firing on the noise of the next increment. The cut is then refined
inside the last few increments: the relative test needs a few increments of new points to fire. A new net
skips the transition points at the head of its segment (they fit neither behaviour's curve and bend a fresh
net into a poor minimum): it first learns the points a quarter of n_init later, then trains from where its
errors settle.

Pauses (additions to the paper, ``pauses=True``): a Table 1 segment in which the robot stands between two
behaviours is no motion pattern; it is split between its neighbours at the end of its longest still run
(where the next behaviour sets off), before Table 2 (see :meth:`CNLPCASegmenter._absorb_pauses`).

Table 2 (redundancy minimisation) is in :mod:`hoapexp.segment.redundancy`.
"""

from __future__ import annotations

import time

import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.params import Flag, Number, OneOf
from hoapexp.progress import progress_bar
from hoapexp.seeds import child_seed
from hoapexp.segment.base import Segment, Segmenter, merge_adjacent
from hoapexp.segment.cnlpca import CNLPCA
from hoapexp.segment.pauses import absorb_pauses
from hoapexp.segment.period import estimate_period
from hoapexp.segment.redundancy import distance_matrix, inv_sq, minimise_redundancy

_COUNT = Number(1, integer=True)


class CNLPCASegmenter(Segmenter):
    """Segment a latent sequence Z (T, 3) into abstract actions, each a CNLPCA closed curve.

    Args:
        n: points assigned per increment (Table 1).
        alpha: allowed relative MSE increase per increment, in (0, 1).
        n_init: points of a new segment's first fit; None: ``init_cycles`` times the estimated cycle length.
        init_cycles: cycles covered by the first fit when ``n_init`` is None.
        floor: absolute MSE slack of the test (latent units squared, per coordinate); None: the larger of
            ``floor_factor`` times the noise variance (from the data's second differences) and ``fit_floor``
            times the fit level (lower-quartile MSE of fresh nets on 8 windows of n_init points): with
            fit_floor 0 (the default) the noise alone sets the floor; a positive fit_floor lets the test
            tolerate the misfit of a closed curve to a recording that repeats itself loosely (motion capture).
        floor_factor, fit_floor: see ``floor``.
        refine: move each cut back to where the old net's point errors jump (within ``refine_back``
            increments before the rejection).
        trim_head: a new segment's net trains from where its errors settle, not on the transition points
            at its head.
        pauses, pause_speed, pause_cycles, pause_end_frac: split segments that are pauses (standing between
            behaviours) between their neighbours, see :meth:`_absorb_pauses`.
        merge: run redundancy minimisation (Table 2).
        merge_threshold: a pair merges when its symmetrised d_avg is below this many median fit RMS errors.
        symmetrise: how d_ij and d_ji become one distance: "mean", "min" or "max".
        merge_veto: a merge is refused when the retrained net's MSE on any part exceeds (1 + merge_veto)
            times (that part's MSE under its own net + the noise variance).
        merge_iter: L-BFGS iterations of a merged net (warm-started from the larger part's net).
        max_train: most points a net trains on per increment (older points are subsampled evenly, the new
            ones always kept); bounds the cost of long segments so time grows linearly with T.
        hidden, warm_iter, max_iter, restarts, weight_decay, backend: of each CNLPCA net (backend "numpy"
            runs the same hand-written passes as "torch", with less overhead per operation).
        seed: seeds the nets' restarts.
        progress: show progress (a bar on a terminal, else one log line: :mod:`hoapexp.progress`).
    """

    params = {
        "n": Number(1, integer=True, note="points assigned per increment"),
        "alpha": Number(0.0, 1.0, low_open=True, high_open=True, note="paper 1: small and positive"),
        "n_init": Number(8, integer=True, none="from the cycle length"),
        "init_cycles": Number(0.0, low_open=True, note="cycles; 1.5-2 works"),
        "floor": Number(0.0, none="estimate the noise level"),
        "floor_factor": Number(0.0),
        "fit_floor": Number(0.0),
        "refine": Flag(),
        "refine_back": Number(0, integer=True, note="increments"),
        "trim_head": Flag(),
        "pauses": Flag(),
        "pause_speed": Number(0.0, low_open=True, note="times the median speed"),
        "pause_cycles": Number(0.0, low_open=True, note="cycles"),
        "pause_end_frac": Number(0.0, 1.0),
        "merge": Flag(),
        "merge_threshold": Number(0.0, low_open=True, note="median fit RMS errors"),
        "symmetrise": OneOf("mean", "min", "max"),
        "merge_veto": Number(0.0),
        "merge_iter": _COUNT,
        "max_train": _COUNT,
        "hidden": _COUNT,
        "warm_iter": _COUNT,
        "max_iter": _COUNT,
        "restarts": _COUNT,
        "weight_decay": Number(0.0),
        "backend": OneOf("torch", "numpy"),
        "seed": Number(0, integer=True),
        "progress": Flag(),
    }
    n_dims = 3
    too_short_hint = "give a longer recording (a few cycles)"

    def __init__(
        self,
        n: int = 10,
        alpha: float = 0.05,
        n_init: int | None = None,
        init_cycles: float = 1.75,
        floor: float | None = None,
        floor_factor: float = 1.0,
        fit_floor: float = 0.0,
        refine: bool = True,
        refine_back: int = 4,
        trim_head: bool = True,
        pauses: bool = True,
        pause_speed: float = 0.1,
        pause_cycles: float = 3.0,
        pause_end_frac: float = 0.4,
        merge: bool = True,
        merge_threshold: float = 1.5,
        symmetrise: str = "mean",
        merge_veto: float = 1.0,
        merge_iter: int = 100,
        max_train: int = 400,
        hidden: int = 3,
        warm_iter: int = 10,
        max_iter: int = 200,
        restarts: int = 3,
        weight_decay: float = 1e-6,
        backend: str = "torch",
        seed: int = 0,
        progress: bool = True,
    ):
        self.n = n
        self.alpha = alpha
        self.n_init = n_init
        self.init_cycles = init_cycles
        self.floor = floor
        self.floor_factor = floor_factor
        self.fit_floor = fit_floor
        self.refine = refine
        self.refine_back = refine_back
        self.trim_head = trim_head
        self.pauses = pauses
        self.pause_speed = pause_speed
        self.pause_cycles = pause_cycles
        self.pause_end_frac = pause_end_frac
        self.merge = merge
        self.merge_threshold = merge_threshold
        self.symmetrise = symmetrise
        self.merge_veto = merge_veto
        self.merge_iter = merge_iter
        self.max_train = max_train
        self.hidden = hidden
        self.warm_iter = warm_iter
        self.max_iter = max_iter
        self.restarts = restarts
        self.weight_decay = weight_decay
        self.backend = backend
        self.seed = seed
        self.progress = progress

    # ------------------------------------------------------------------ checks
    def _check_together(self) -> None:
        if self.max_train < 2 * self.n:
            raise ConfigError("max_train", self.max_train, f"an integer >= 2 * n = {2 * self.n}")

    def min_samples(self) -> int:
        """The first fit and one increment: ``n_init`` points (at least 8 when it comes from the cycle length,
        a longer cycle asks for more once its length is known) and ``n``."""
        n_init = 8 if self.n_init is None else int(self.n_init)
        return max(n_init + self.n, 3 * n_init // 2)

    def _net(self, k: int, kind: int = 0) -> CNLPCA:
        """The k-th net fitted (``kind`` 0: a segment's, 1: a window of the fit level's), seeded with its own
        child of the segmenter's seed (:func:`hoapexp.seeds.child_seed`)."""
        return CNLPCA(hidden=self.hidden, weight_decay=self.weight_decay, max_iter=self.max_iter,
                      warm_iter=self.warm_iter, restarts=self.restarts, seed=child_seed(self.seed, kind, k),
                      backend=self.backend)

    # ------------------------------------------------------------------ Table 1
    def _fit_level(self, Z: np.ndarray, windows: int = 8) -> float:
        """How well a fresh net fits n_init points where the data is at its most regular: the lower quartile
        of the MSEs of fresh nets on evenly spread windows. On real recordings the misfit of a closed curve,
        not the sensor noise, is the level an increment's MSE wanders by."""
        starts = np.linspace(0, len(Z) - self.n_init_, windows).round().astype(int)
        mses = [self._net(i, 1).fit(Z[a : a + self.n_init_]).mse(Z[a : a + self.n_init_])
                for i, a in enumerate(starts)]
        self.n_fits_ += windows
        return float(np.quantile(mses, 0.25))

    def _train_set(self, Z: np.ndarray, s: int, e: int) -> np.ndarray:
        """Points [s, e) to train on: all of them, or the last n plus an even subsample of the rest."""
        if e - s <= self.max_train:
            return Z[s:e]
        keep = self.max_train - self.n
        old = np.linspace(s, e - self.n - 1, keep).round().astype(int)
        return np.concatenate([Z[old], Z[e - self.n : e]])

    @staticmethod
    def _step(high: np.ndarray) -> int:
        """The index c that best splits a boolean run into well-fitting then badly-fitting points:
        minimises (bad points before c) + (good points from c on)."""
        before_bad = np.r_[0, np.cumsum(high)]
        after_good = np.r_[np.cumsum((~high)[::-1])[::-1], 0]
        return int(np.argmin(before_bad + after_good))

    def _threshold(self, net: CNLPCA, pts: np.ndarray, floor: float) -> float:
        """A point fits badly when its squared error exceeds 4x the typical one (or 3 floors)."""
        return 4.0 * max(float(np.median(net.point_errors(pts))), 3.0 * floor)

    def _refine_cut(self, net: CNLPCA, Z: np.ndarray, ts: int, e: int, floor: float) -> int:
        """Where the old net's point errors jump, within the last increments before the rejection at e."""
        lo = max(ts + self.n_init_ // 2, e - self.refine_back * self.n)
        hi = min(e + self.n, len(Z))
        if lo >= e:
            return e
        thr = self._threshold(net, self._train_set(Z, ts, e), floor)
        c = lo + self._step(net.point_errors(Z[lo:hi]) > thr)
        return min(c, e)

    def _start(self, Z: np.ndarray, s: int, k: int, floor: float) -> tuple[int, int, CNLPCA]:
        """A new net at s: returns (training start, end of its first points, net).

        The points just after a cut are often a transition between two behaviours: they fit neither curve
        and bend a fresh net into a poor local minimum. So the fresh net first learns n_init points a
        quarter of n_init after s, then the head [s, s + n_init / 4) is scanned and training starts where
        its errors settle; head points before that stay in the segment but are not trained on.
        """
        T = len(Z)
        skip = self.n_init_ // 4 if (s > 0 and self.trim_head) else 0
        skip = min(skip, max(T - s - self.n_init_, 0))
        e = min(s + skip + self.n_init_, T)
        net = self._net(k).fit(Z[s + skip : e])
        self.n_fits_ += 1
        if skip == 0:
            return s, e, net
        thr = self._threshold(net, Z[s + skip : e], floor)
        bad = net.point_errors(Z[s : s + skip]) > thr
        # the head is bad points followed by good ones: _step finds good-then-bad, so reverse the run
        h = skip - self._step(bad[::-1])
        h = int(np.clip(h, 0, skip))
        if h < skip:
            net.fit(self._train_set(Z, s + h, e), warm_start=True, max_iter=self.warm_iter * 3)
            self.n_fits_ += 1
        return s + h, e, net

    def _segment(self, Z: np.ndarray, floor: float, bar) -> list[tuple[int, int, CNLPCA, int]]:
        """Table 1: (start, end, net, training start) of each segment, in time order, covering [0, T)."""
        T, n = len(Z), self.n
        out: list[tuple[int, int, CNLPCA, int]] = []
        s, k = 0, 0
        while s < T:
            if T - s < max(8, n) and out:
                # a tail too short for a net of its own joins the previous segment
                s0, _, net0, ts0 = out.pop()
                out.append((s0, T, net0, ts0))
                bar.update(T - s)
                break
            ts, e, net = self._start(Z, s, k, floor)
            k += 1
            bar.update(e - s)
            mse_old = net.mse(Z[ts:e])
            while e < T:
                e_new = min(e + n, T)
                saved = net.params_.copy()
                train = self._train_set(Z, ts, e_new)
                net.fit(train, warm_start=True)
                self.n_fits_ += 1
                mse_new = net.mse(train)
                self.trace_.append((s, e_new, mse_old, mse_new))
                if mse_new < (1.0 + self.alpha) * mse_old + floor:
                    mse_old = mse_new
                    bar.update(e_new - e)
                    e = e_new
                    continue
                net.params_ = saved  # the net as it was before the rejected points
                if self.refine:
                    c = self._refine_cut(net, Z, ts, e, floor)
                    if c < e:
                        net.fit(self._train_set(Z, ts, c), warm_start=True)
                        bar.update(c - e)
                        e = c
                break
            out.append((s, e, net, ts))
            s = e
        return out

    # ------------------------------------------------------------------ pauses
    def _absorb_pauses(self, Z: np.ndarray, raw: list):
        """Split pause segments between their neighbours (:func:`hoapexp.segment.pauses.absorb_pauses`)."""
        period = self.period_ if np.isfinite(self.period_) else self.n_init_ / self.init_cycles
        kept, spans, self.pauses_ = absorb_pauses(Z, raw, period, self.pause_speed, self.pause_cycles,
                                                  self.pause_end_frac)
        return kept, spans

    # ------------------------------------------------------------------ fit
    def _fit_checked(self, Z: np.ndarray) -> None:
        """Segment Z (T, 3); see the class doc for the results (attributes ending in ``_``)."""
        t0 = time.perf_counter()
        T = len(Z)
        self.period_ = estimate_period(Z) if self.n_init is None else float("nan")
        if self.n_init is not None:
            self.n_init_ = int(self.n_init)
        else:
            self.n_init_ = max(int(round(self.init_cycles * self.period_)), 8)
        self.require_samples(T, max(self.n_init_ + self.n, 3 * self.n_init_ // 2),
                             f"n_init={self.n_init_} + increments")
        self.n_fits_ = 0
        self.noise_var_ = _noise_variance(Z)
        self.floor_ = self._floor(Z)
        self.trace_: list[tuple[int, int, float, float]] = []
        with progress_bar(total=T, desc="cnlpca segmentation", unit="pt", progress=self.progress) as bar:
            raw = self._segment(Z, self.floor_, bar)
        t1 = time.perf_counter()
        self.table1_segments_ = [Segment(s, e, i) for i, (s, e, *_) in enumerate(raw)]
        raw, spans = self._absorb_pauses(Z, raw) if self.pauses else (raw, [(s, e) for s, e, *_ in raw])
        self.segments_before_merge_ = [Segment(s, e, i) for i, (s, e) in enumerate(spans)]
        self.nets_before_merge_ = [r[2] for r in raw]
        self._merge(Z, raw, spans)
        t2 = time.perf_counter()
        self.timings_ = {"segment_s": t1 - t0, "merge_s": t2 - t1, "total_s": t2 - t0}

    def _floor(self, Z: np.ndarray) -> float:
        """The test's absolute slack: ``floor``, or the larger of ``floor_factor`` noise variances and
        ``fit_floor`` times the fit level (sets ``fit_level_``)."""
        if self.floor is not None:
            return float(self.floor)
        # real recordings (motion capture): the closed-curve misfit, not the noise, sets the level
        self.fit_level_ = self._fit_level(Z) if self.fit_floor > 0 else float("nan")
        floor = self.floor_factor * self.noise_var_
        if self.fit_floor > 0:
            floor = max(floor, self.fit_floor * self.fit_level_)
        return floor

    def _merge(self, Z: np.ndarray, raw: list, spans: list[tuple[int, int]]) -> None:
        """Table 2 on the segments: ``actions_`` (one net per group), ``segments_``, ``D_`` and the log."""
        res = minimise_redundancy(
            Z, [r[2] for r in raw], [(ts, e) for _, e, _, ts in raw], self.floor_, self.noise_var_, self._net,
            merge=self.merge, threshold=self.merge_threshold, symmetrise=self.symmetrise,
            veto=self.merge_veto, merge_iter=self.merge_iter, max_points=2 * self.max_train)
        self.D_before_, self.D_threshold_, self.merge_log_ = res.D_before, res.D_threshold, res.log
        self.n_fits_ += res.n_fits
        groups = res.groups
        # action ids in order of first appearance
        first = sorted(range(len(groups)), key=lambda g: min(groups[g].members))
        action_of = {}
        for a, g in enumerate(first):
            for m in groups[g].members:
                action_of[m] = a
        self.actions_ = [groups[g].net for g in first]
        self.D_ = inv_sq(distance_matrix([groups[g] for g in first], self.symmetrise))
        self.segments_ = merge_adjacent([Segment(s, e, action_of[i]) for i, (s, e) in enumerate(spans)])


def _noise_variance(Z: np.ndarray) -> float:
    """Per-coordinate white-noise variance from second differences: var(d2 z) = 6 sigma^2 for white noise.

    The median absolute deviation keeps the smooth motion's own curvature and the jumps at transitions out.
    """
    d2 = Z[2:] - 2.0 * Z[1:-1] + Z[:-2]
    mad = np.median(np.abs(d2 - np.median(d2, 0)), 0) * 1.4826
    return float(np.mean(mad**2) / 6.0)
