"""Segmentation into behaviours, each a curve in latent space: a cycle, a stroke or a still posture.

Every scale comes from the recording (reported as ``estimates_``):

1. **Cycle period** ``P`` (:func:`hoapexp.segment.period.estimate_period`: the median over 10 s windows of the
   first clear autocorrelation peak, lags 0.2-4 s): the time scale of the motion. The latent is averaged in
   blocks to a working rate of about ``samples_per_cycle`` points a cycle, so every later step sees each
   recording at the same resolution relative to its own motion, whatever the sensor's rate.
2. **Noise level** ``noise_var`` (per coordinate, from the second differences at the recording's own rate,
   divided by the block length): errors below it are indistinguishable, so it is added to every error
   before errors are compared.
3. **Candidate cuts.** Within one behaviour the statistics of one cycle (the mean and the spread of the
   latent over a window of one period) stay put; at a change of behaviour they move. Kernel change-point
   detection (``ruptures.KernelCPD``, Gaussian kernel of median-heuristic width) finds where, with segments
   of at least half a cycle and a penalty of ``P / 2`` working samples: a cut must account for at least
   half a cycle of data that one segment would explain badly.
4. **A model per segment**: the kind with the lowest BIC among cycle (the circular CNLPCA net of paper 1),
   stroke (an open NLPCA curve) and still (one posture) (:mod:`hoapexp.segment.models`).
5. **One scale-free test of "the same behaviour"** (paper 1's Table 2 distance, made relative): for two
   stretches A and B with models m_A and m_B,

       D(A, B) = 1/2 [ log10 (e(B | m_A) / e(B | m_B)) + log10 (e(A | m_B) / e(A | m_A)) ],

   e = mean squared error + noise_var: how many times worse each model explains the other's points than
   their own. A and B are one behaviour when D < log10(``merge_ratio``). The test (a) joins neighbouring
   segments, closest first (a false candidate cut disappears), and (b) groups segments anywhere in the
   recording into one abstract action (the redundancy minimisation of paper 1's Table 2).
6. **Cuts placed by the models**: each cut moves, within half a period, to where the point errors of the two
   neighbouring models cross (the split that the two models explain best).
7. **Transitions.** A segment shorter than a behaviour (``min_cycles`` periods) that does not repeat itself
   and that the end of the behaviour before it, a pause (a posture standing, drifting or swaying once: a
   quadratic over time) and the start of the behaviour after it explain within ``transition_ratio`` of the
   error the neighbours make on their own points, is the passage from one behaviour to the next (stopping,
   standing, setting off): it is shared between its neighbours at its middle. The recording's first or
   last segment that short and unrepeated joins its only neighbour. A transition belongs to neither
   behaviour: the grouping of step 5 (b) compares segments without the transitions shared into them.

Three alternatives, each off by default (``docs/recognition.md`` measures them): ``time_scales="local"``
finds candidates at each window's own period (:mod:`hoapexp.segment.scales`); ``same_behaviour="mixture"``
reads the threshold on D from a two-component mixture on the candidates' distances, where BIC finds two
groups (:mod:`hoapexp.segment.threshold`); ``placement="passage"`` puts a cut at the middle of a modelled
pause between two behaviours (:mod:`hoapexp.segment.transition`).

Outputs (scikit-learn style): ``segments_`` (time order, tiling [0, T)), ``actions_`` (one model per action;
a :class:`~hoapexp.segment.cnlpca.CNLPCA` net for cycles), ``kinds_`` (per action), ``segment_kinds_``,
``segments_before_merge_`` (the candidate segmentation, each its own action), ``nets_before_merge_``,
``transitions_`` (their spans, recording frames), ``D_`` (between the actions), ``merge_log_``,
``estimates_``, ``timings_``; :meth:`segment_distances` gives D between the final segments.
"""

from __future__ import annotations

import time

import numpy as np
import ruptures as rpt
from scipy.ndimage import uniform_filter1d

from hoapexp.errors import DataError
from hoapexp.params import Flag, Names, Number, OneOf
from hoapexp.progress import progress_bar
from hoapexp.segment.base import Segment, Segmenter, merge_adjacent
from hoapexp.segment.cnlpca import CNLPCA
from hoapexp.segment.incremental import _noise_variance
from hoapexp.segment.models import KINDS, OpenCurve, fit_segment_model
from hoapexp.segment.period import _first_peak, estimate_period
from hoapexp.segment.scales import PeriodProfile, local_periods, union_cuts
from hoapexp.segment.threshold import mixture_split
from hoapexp.segment.transition import read_passage


class _Part:
    """A stretch [a, b) of the working-rate latent, its best model and that model's error on it."""

    __slots__ = ("a", "b", "model", "err")

    def __init__(self, a: int, b: int, model, err: float):
        self.a, self.b, self.model, self.err = a, b, model, err


def same_behaviour_distance(m_a, X_a: np.ndarray, e_a: float, m_b, X_b: np.ndarray, e_b: float,
                            noise_var: float) -> float:
    """D(A, B) of the module doc: stretches X_a, X_b (n, d), their models and those models' own errors."""
    d_ab = np.log10((m_a.mse(X_b) + noise_var) / (e_b + noise_var))
    d_ba = np.log10((m_b.mse(X_a) + noise_var) / (e_a + noise_var))
    return float(0.5 * (d_ab + d_ba))


class CurveSegmenter(Segmenter):
    """Segment a latent sequence Z (T, d) into behaviours and abstract actions (see the module doc).

    Args:
        rate_hz: sample rate of Z.
        samples_per_cycle: working-rate points per estimated cycle.
        merge_ratio: two stretches are one behaviour when each one's model explains the other's points
            within this factor of its own error (the geometric mean of the two ways).
        transition_ratio: a short unrepeated segment is a transition when its neighbours (and a pause)
            explain it within this factor of the error they make on their own points.
        min_cycles: the shortest behaviour, in cycle periods.
        kinds: the model kinds a segment may take (cycle must be one).
        default_period_s: the cycle period of a recording that shows no repeated motion at all.
        hidden, max_iter, restarts, weight_decay, backend: of each CNLPCA and open-curve net.
        max_train: most points a net trains on (spread evenly over its segment).
        seed, progress: seeds of the nets; a progress bar.
    """

    params = {"rate_hz": Number(0.0, low_open=True, note="samples per second"),
              "samples_per_cycle": Number(8, integer=True),
              "merge_ratio": Number(1.0, low_open=True, note="a ratio of errors"),
              "transition_ratio": Number(1.0, low_open=True, note="a ratio of errors"),
              "min_cycles": Number(0.0, low_open=True, note="cycle periods"),
              "kinds": Names(KINDS, "cycle"),
              "default_period_s": Number(0.0, low_open=True, note="seconds"),
              "time_scales": OneOf("global", "local"), "same_behaviour": OneOf("ratio", "mixture"),
              "placement": OneOf("crossing", "passage"),
              "hidden": Number(1, integer=True), "max_iter": Number(1, integer=True),
              "restarts": Number(1, integer=True), "weight_decay": Number(0.0),
              "backend": OneOf("torch", "numpy"), "max_train": Number(20, integer=True),
              "seed": Number(0, integer=True), "progress": Flag()}
    before_merge_note = ("its candidate cuts: a change of behaviour passes through a transition (stopping, "
                         "setting off) that is a segment of its own until transitions are shared between "
                         "their neighbours, so its two cuts sit either side of the labelled cut")

    def __init__(self, rate_hz: float = 100.0, samples_per_cycle: int = 30, merge_ratio: float = 8.0,
                 transition_ratio: float = 8.0, min_cycles: float = 2.0,
                 kinds: list[str] | tuple[str, ...] = KINDS, default_period_s: float = 1.0,
                 time_scales: str = "global", same_behaviour: str = "ratio", placement: str = "crossing",
                 hidden: int = 3,
                 max_iter: int = 200, restarts: int = 3, weight_decay: float = 1e-6, backend: str = "numpy",
                 max_train: int = 400, seed: int = 0, progress: bool = True):
        self.rate_hz = rate_hz
        self.samples_per_cycle = samples_per_cycle
        self.merge_ratio = merge_ratio
        self.transition_ratio = transition_ratio
        self.min_cycles = min_cycles
        self.kinds = kinds
        self.default_period_s = default_period_s
        self.time_scales = time_scales
        self.same_behaviour = same_behaviour
        self.placement = placement
        self.hidden = hidden
        self.max_iter = max_iter
        self.restarts = restarts
        self.weight_decay = weight_decay
        self.backend = backend
        self.max_train = max_train
        self.seed = seed
        self.progress = progress

    def min_samples(self) -> int:
        """Samples below which no segmentation is attempted: two default periods at ``rate_hz``."""
        return int(np.ceil(2 * self.default_period_s * self.rate_hz))

    # ------------------------------------------------------------------ models
    def _net_args(self, k: int) -> dict:
        return dict(hidden=self.hidden, weight_decay=self.weight_decay, max_iter=self.max_iter,
                    restarts=self.restarts, backend=self.backend, seed=self.seed + 7919 * k)

    def _fit(self, X: np.ndarray, a: int = 0) -> _Part:
        """A part [a, a + len(X)) with the closed curve (CNLPCA net) of X (n, d): the model every comparison
        of stretches uses, whatever kind the stretch is finally given."""
        self._k += 1
        train = X if len(X) <= self.max_train else \
            X[np.linspace(0, len(X) - 1, self.max_train).round().astype(int)]
        model = CNLPCA(**self._net_args(self._k)).fit(train)
        return _Part(a, a + len(X), model, model.mse(X))

    def _kind_model(self, X: np.ndarray):
        """The model of the best kind for X (n, d), chosen on its interior (an eighth of a cycle at each end
        may still belong to a transition): (model, {kind: BIC})."""
        self._k += 1
        k, e = self._k, self._edge
        inner = X[e : len(X) - e] if len(X) > 4 * e else X
        return fit_segment_model(inner, self.noise_var_, lambda: CNLPCA(**self._net_args(k)),
                                 lambda: OpenCurve(**self._net_args(k + 100003)), kinds=tuple(self.kinds),
                                 max_points=self.max_train)

    def _d(self, Zw: np.ndarray, p: _Part, q: _Part) -> float:
        return same_behaviour_distance(p.model, Zw[p.a:p.b], p.err, q.model, Zw[q.a:q.b], q.err,
                                       self.noise_var_)

    # ------------------------------------------------------------------ stages
    def _working(self, Z: np.ndarray) -> np.ndarray:
        """Block means of ``step_`` samples: the working-rate latent (T // step_ rows, the tail dropped)."""
        s = self.step_
        n = len(Z) // s
        return Z[: n * s].reshape(n, s, Z.shape[1]).mean(1)

    def _candidates_at(self, Zw: np.ndarray, P: float) -> list[int]:
        """Kernel change points of the one-cycle statistics (mean and spread over a window of P samples),
        segments of at least P / 2, penalty P / 2."""
        w = max(int(round(P)), 2)
        m = uniform_filter1d(Zw, w, axis=0, mode="nearest")
        v = np.sqrt(np.maximum(uniform_filter1d(Zw * Zw, w, axis=0, mode="nearest") - m * m, 0.0))
        F = np.concatenate([m, v], axis=1)
        F = (F - F.mean(0)) / max(float(np.sqrt(F.var(0).sum())), 1e-12)
        min_size = max(int(round(P / 2)), 2)
        if len(F) < 2 * min_size:
            return []
        bk = rpt.KernelCPD(kernel="rbf", min_size=min_size, jump=1).fit(F).predict(pen=float(P / 2))
        return [int(b) for b in bk[:-1]]

    def _candidates(self, Zw: np.ndarray, P: float) -> list[int]:
        """Candidate cuts at the recording's period, or (``time_scales=local``) at each scale of the local
        periods, each kept where a window of that scale covers it, united (:mod:`hoapexp.segment.scales`)."""
        self.penalty_ = float(P / 2)
        if self.time_scales == "global":
            self.scales_ = [float(P)]
            return self._candidates_at(Zw, P)
        self.scales_ = self._profile.scales()
        return union_cuts([(sc, [c for c in self._candidates_at(Zw, sc) if sc in self._profile.scales_at(c)])
                           for sc in self.scales_])

    def _merge_neighbours(self, Zw: np.ndarray, parts: list[_Part], thr: float) -> list[_Part]:
        """Join the closest neighbouring pair while its D is below thr (refitting the joined part)."""
        d = [self._d(Zw, parts[i], parts[i + 1]) for i in range(len(parts) - 1)]
        while d:
            i = int(np.argmin(d))
            if d[i] >= thr:
                break
            parts[i : i + 2] = [self._fit(Zw[parts[i].a:parts[i + 1].b], parts[i].a)]
            lo, hi = max(i - 1, 0), min(i + 1, len(parts) - 1)
            d[lo : i + 2] = [self._d(Zw, parts[j], parts[j + 1]) for j in range(lo, hi)]
        return parts

    def _period(self, p: _Part) -> float:
        """The cycle period (working samples) of a part: its own, or the recording's with one time scale."""
        return self._profile.at(p.a, p.b)

    def _place_cuts(self, Zw: np.ndarray, parts: list[_Part]) -> None:
        """Move each cut, within half the longer period of its two parts, to where the two models explain
        the points around it best: where their errors cross (``placement=crossing``), or the middle of the
        passage from one to the other (``placement=passage``, :mod:`hoapexp.segment.transition`)."""
        for p, q in zip(parts[:-1], parts[1:], strict=True):
            span = max(int(round(0.5 * max(self._period(p), self._period(q)))), 1)
            lo, hi = max(p.a + 1, p.b - span), min(q.b - 1, p.b + span)
            if hi - lo >= 2:
                p.b = q.a = lo + self._cut(Zw, p, q, lo, hi)

    def _cut(self, Zw: np.ndarray, p: _Part, q: _Part, a: int, b: int) -> int:
        """The cut in Zw[a:b] (relative to a) between p's model and q's: where their errors cross
        (``placement=crossing``), or the middle of the pause of their passage (``placement=passage``,
        :func:`~hoapexp.segment.transition.read_passage`)."""
        X = Zw[a:b]
        ep, eq = p.model.point_errors(X), q.model.point_errors(X)
        if self.placement == "crossing":
            return int(np.argmin(np.r_[0.0, np.cumsum(ep)] + np.r_[np.cumsum(eq[::-1])[::-1], 0.0]))
        return read_passage(X, ep, eq, 0.5 * (p.err + q.err) + self.noise_var_, order=1)["cut"]

    def _repeats(self, X: np.ndarray) -> bool:
        """Whether X (n, d) repeats itself at least ``min_cycles`` times (a clear autocorrelation peak)."""
        lag = _first_peak(X, 2, len(X) // 2) if len(X) >= 8 else None
        return lag is not None and len(X) >= self.min_cycles * lag

    @staticmethod
    def _pause_reading(Zw: np.ndarray, p: _Part, q: _Part, a: int, b: int) -> float:
        """Mean squared error per coordinate of the best reading of Zw[a:b] as the end of p's behaviour, a
        pause and the start of q's (:func:`~hoapexp.segment.transition.read_passage`)."""
        X = Zw[a:b]
        return read_passage(X, p.model.point_errors(X), q.model.point_errors(X))["mse"]

    def _min_len(self, p: _Part) -> int:
        """The shortest behaviour at p, in working samples: ``min_cycles`` of its period."""
        return max(int(round(self.min_cycles * self._period(p))), 2)

    def _is_transition(self, Zw: np.ndarray, parts: list[_Part], i: int, thr: float) -> bool:
        """Whether parts[i] is short, unrepeated and (between two others) read as the end of the one
        before, a pause and the start of the one after within ``thr`` of their own errors."""
        t = parts[i]
        if t.b - t.a >= self._min_len(t) or self._repeats(Zw[t.a:t.b]):
            return False
        if i == 0 or i == len(parts) - 1:
            return True
        p, q, s2 = parts[i - 1], parts[i + 1], self.noise_var_
        e = self._pause_reading(Zw, p, q, t.a, t.b)
        return bool(np.log10((e + s2) / (0.5 * (p.err + q.err) + s2)) < thr)

    def _share(self, Zw: np.ndarray, parts: list[_Part], i: int) -> None:
        """Give the transition parts[i] to its neighbours: the first or last to its only neighbour; between
        two, cut at its middle (``placement=crossing``) or at the middle of the pause of its passage
        (``placement=passage``)."""
        t = parts.pop(i)
        if i == 0:
            parts[0].a = t.a
        elif i == len(parts):
            parts[-1].b = t.b
        else:
            p, q = parts[i - 1], parts[i]
            cut = (t.a + t.b) // 2 if self.placement == "crossing" else t.a + self._cut(Zw, p, q, t.a, t.b)
            p.b = q.a = min(max(cut, p.a + 1), q.b - 1)

    def _transitions(self, Zw: np.ndarray, parts: list[_Part], thr: float
                     ) -> tuple[list[_Part], list[tuple[int, int]]]:
        """Share transitions between their neighbours (module doc, step 7), shortest first."""
        spans: list[tuple[int, int]] = []
        kept: set[tuple[int, int]] = set()
        while len(parts) > 1:
            cand = []
            for i, t in enumerate(parts):
                if (t.a, t.b) in kept:
                    continue
                if self._is_transition(Zw, parts, i, thr):
                    cand.append((t.b - t.a, i))
                elif 0 < i < len(parts) - 1 and t.b - t.a < self._min_len(t):
                    kept.add((t.a, t.b))  # short, but not a passage between these neighbours
            if not cand:
                break
            _, i = min(cand)
            spans.append((parts[i].a, parts[i].b))
            self._share(Zw, parts, i)
        return parts, spans

    @staticmethod
    def _core(Zw: np.ndarray, p: _Part, transitions: list[tuple[int, int]]) -> np.ndarray:
        """The points of p outside the transitions shared into it (all of p where fewer than 8 are left):
        what p's behaviour is compared on, its passages belonging to neither of their neighbours."""
        keep = np.ones(p.b - p.a, bool)
        for a, b in transitions:
            keep[max(a, p.a) - p.a : max(min(b, p.b) - p.a, 0)] = False
        X = Zw[p.a:p.b]
        return X[keep] if keep.sum() >= 8 else X

    def _actions(self, Zw: np.ndarray, parts: list[_Part], thr: float, transitions: list[tuple[int, int]]
                 ) -> tuple[list[list[int]], list[_Part]]:
        """Group the parts into actions: merge the closest pair of groups while D < thr (Table 2), each part
        taken without its transitions."""
        groups = [[i] for i in range(len(parts))]
        gX = [self._core(Zw, p, transitions) for p in parts]
        gp = [self._fit(X) for X in gX]
        self.merge_log_: list[dict] = []
        while len(groups) > 1:
            best = None
            for i in range(len(groups)):
                for j in range(i + 1, len(groups)):
                    d = same_behaviour_distance(gp[i].model, gX[i], gp[i].err, gp[j].model, gX[j], gp[j].err,
                                                self.noise_var_)
                    if best is None or d < best[0]:
                        best = (d, i, j)
            d, i, j = best
            if d >= thr:
                break
            self.merge_log_.append({"a": groups[i], "b": groups[j], "D": d})
            X = np.concatenate([gX[i], gX[j]])
            keep = [k for k in range(len(groups)) if k not in (i, j)]
            groups = [groups[k] for k in keep] + [sorted(groups[i] + groups[j])]
            gX = [gX[k] for k in keep] + [X]
            gp = [gp[k] for k in keep] + [self._fit(X)]
        order = sorted(range(len(groups)), key=lambda g: min(groups[g]))
        self._gX = [gX[g] for g in order]
        return [groups[g] for g in order], [gp[g] for g in order]

    # ------------------------------------------------------------------ fit
    def _fit_checked(self, Z: np.ndarray) -> None:
        """The outputs of the module doc, from Z (T, d) sampled at ``rate_hz``."""
        t0 = time.perf_counter()
        Zw, P, periodic = self._scales(Z)
        with progress_bar(total=4, desc="curve segmentation", unit="steps", progress=self.progress) as bar:
            bounds = [0] + self._candidates(Zw, P) + [len(Zw)]
            parts = [self._fit(Zw[a:b], a) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
            thr = self._threshold(Zw, parts)
            self.segments_before_merge_ = self._to_full([p.a for p in parts], list(range(len(parts))), len(Z))
            self.nets_before_merge_ = [p.model for p in parts]
            bar.update()
            parts = self._merge_neighbours(Zw, parts, thr)
            self._place_cuts(Zw, parts)
            bar.update()
            parts, transitions = self._transitions(Zw, parts, float(np.log10(self.transition_ratio)))
            bar.update()
            groups, gparts = self._actions(Zw, parts, thr, transitions)
            bar.update()
        self._set_actions(parts, groups, gparts, transitions, len(Z))
        self._Zw = Zw
        r, s = float(self.rate_hz), self.step_
        self.estimates_ = {
            "period_s": self.period_ / r, "periodic": periodic, "working_rate_hz": r / s,
            "noise_std": float(np.sqrt(self.noise_var_)), "candidate_penalty": self.penalty_,
            "time_scales_s": [sc * s / r for sc in self.scales_],
            "min_behaviour_s": max(int(round(self.min_cycles * P)), 2) * s / r, "same_behaviour_D": thr,
            "same_behaviour_from": self.threshold_from_, "mixture": self.mixture_,
            "transition_D": float(np.log10(self.transition_ratio))}
        self.timings_ = {"total_s": time.perf_counter() - t0}

    def _threshold(self, Zw: np.ndarray, parts: list[_Part]) -> float:
        """The same-behaviour threshold on D: log10(``merge_ratio``), or (``same_behaviour=mixture``) the
        split of the two-component mixture on D between every pair of candidate segments
        (:mod:`hoapexp.segment.threshold`; log10(``merge_ratio``) where BIC finds no two groups). Sets
        ``threshold_from_`` ("ratio" or "mixture") and ``mixture_`` (the fit, or None)."""
        fixed = float(np.log10(self.merge_ratio))
        self.threshold_from_, self.mixture_ = "ratio", None
        if self.same_behaviour == "ratio":
            return fixed
        d = [self._d(Zw, p, q) for i, p in enumerate(parts) for q in parts[i + 1:]]
        self.mixture_ = mixture_split(np.array(d))
        if self.mixture_["split"] is None:
            return fixed
        self.threshold_from_ = "mixture"
        return float(self.mixture_["split"])

    def _scales(self, Z: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """Steps 1-2 of the module doc: the working-rate latent, the period in its samples, and whether the
        recording repeats at all; sets ``period_``, ``step_``, ``noise_var_`` and the period profile (one
        period everywhere, or with ``time_scales=local`` each window's own)."""
        r = float(self.rate_hz)
        self._k = 0
        win = dict(window=int(round(10 * r)), min_lag=max(int(round(0.2 * r)), 2), max_lag=int(round(4 * r)))
        try:
            period = estimate_period(Z, **win)
            periodic = True
        except DataError:
            period, periodic = self.default_period_s * r, False
        self.period_ = float(period)
        self.step_ = max(1, int(round(period / self.samples_per_cycle)))
        Zw = self._working(Z)
        P = self.period_ / self.step_
        windows = local_periods(Z, **win) if self.time_scales == "local" else []
        self._profile = PeriodProfile(windows, self.period_).scaled(self.step_)
        self._edge = max(1, int(round(P / 8)))
        # white noise of the recording's own samples, averaged over blocks of step_ samples
        self.noise_var_ = max(_noise_variance(Z) / self.step_, 1e-12 * float(Zw.var(0).sum()))
        return Zw, P, periodic

    def _set_actions(self, parts: list[_Part], groups: list[list[int]], gparts: list[_Part],
                     transitions: list[tuple[int, int]], T: int) -> None:
        """The final outputs: each action's model of its best kind, the segments, D between the actions."""
        action_of = {i: a for a, g in enumerate(groups) for i in g}
        kinded = [self._kind_model(X) for X in self._gX]
        self.actions_ = [m for m, _ in kinded]
        self.kinds_ = [m.kind for m in self.actions_]
        self.kind_bic_ = [scores for _, scores in kinded]
        self.segments_ = merge_adjacent(self._to_full([p.a for p in parts], [action_of[i] for i in
                                                                             range(len(parts))], T))
        self.segment_kinds_ = [self.kinds_[s.action] for s in self.segments_]
        self.transitions_ = [(a * self.step_, b * self.step_) for a, b in transitions]
        n = len(gparts)
        self.D_ = np.zeros((n, n))
        for i in range(n):
            for j in range(i + 1, n):
                self.D_[i, j] = self.D_[j, i] = same_behaviour_distance(
                    gparts[i].model, self._gX[i], gparts[i].err, gparts[j].model, self._gX[j], gparts[j].err,
                    self.noise_var_)

    def segment_distances(self) -> np.ndarray:
        """(S, S) D between the final segments (each fitted its own best-kind model now)."""
        s = self.step_
        parts = [self._fit(self._Zw[g.start // s : max(g.end // s, g.start // s + 2)], g.start // s)
                 for g in self.segments_]
        n = len(parts)
        out = np.zeros((n, n))
        for i in range(n):
            for j in range(i + 1, n):
                out[i, j] = out[j, i] = self._d(self._Zw, parts[i], parts[j])
        return out

    def _to_full(self, starts: list[int], actions: list[int], T: int) -> list[Segment]:
        """Segments in recording frames tiling [0, T), from the parts' working-rate starts."""
        s = self.step_
        bounds = [0] + [a * s for a in starts[1:]] + [T]
        return [Segment(int(a), int(b), int(act)) for a, b, act in zip(bounds[:-1], bounds[1:], actions,
                                                                         strict=True)]
