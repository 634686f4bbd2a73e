"""A modern change-point peer: ruptures' KernelCPD (kernel change-point detection, Arlot et al. 2019).

Exact penalised (PELT) search with a Gaussian (rbf) kernel, so it needs no number of cuts: a cut is kept
when it lowers the kernel cost by more than the penalty. The default penalty is ``pen_per_log`` * log(T):
the rbf kernel's cost of a segment is at most its length, whatever the data's scale (ruptures sets the
kernel width by the median heuristic), and a log(T) penalty is the usual BIC-like choice. Given
``n_bkps`` it returns exactly that many cuts instead. ``min_size_s`` is the shortest segment; ``jump_s``
the grid of candidate cuts (a coarser grid is much faster on long recordings).
"""

from __future__ import annotations

import numpy as np
import ruptures as rpt

from hoapexp.params import Flag, Number, OneOf
from hoapexp.segment.base import Segment, from_bkps
from hoapexp.segment.baseline_common import RATE, SECONDS, BaselineSegmenter, frames


class KernelCPD(BaselineSegmenter):
    """Penalised kernel change-point detection (ruptures.KernelCPD).

    Args:
        rate_hz: sample rate of Z.
        kernel: ruptures kernel: rbf | linear | cosine.
        pen_per_log: penalty per log(T) (ignored when ``pen`` or ``n_bkps`` is given).
        pen: an explicit penalty.
        n_bkps: the number of cuts, when known.
        min_size_s: shortest segment, seconds.
        jump_s: spacing of candidate cuts, seconds.
        standardize: z-score each dimension first (the rbf kernel's one width then suits every dimension).
    """

    params = {"rate_hz": RATE, "kernel": OneOf("rbf", "linear", "cosine"),
              "pen_per_log": Number(0.0, low_open=True),
              "pen": Number(0.0, low_open=True, none="pen_per_log * log(T)"),
              "n_bkps": Number(0, integer=True, none="penalised"), "min_size_s": SECONDS, "jump_s": SECONDS,
              "standardize": Flag()}

    def __init__(self, rate_hz: float = 120.0, kernel: str = "rbf", pen_per_log: float = 2.0,
                 pen: float | None = None, n_bkps: int | None = None, min_size_s: float = 1.0,
                 jump_s: float = 0.05, standardize: bool = True):
        self.rate_hz = rate_hz
        self.kernel = kernel
        self.pen_per_log = pen_per_log
        self.pen = pen
        self.n_bkps = n_bkps
        self.min_size_s = min_size_s
        self.jump_s = jump_s
        self.standardize = standardize

    def min_samples(self) -> int:
        return 2 * frames(self.min_size_s, float(self.rate_hz), "min_size_s", 2)

    def _fit_checked(self, Z: np.ndarray) -> None:
        """Sets ``segments_``, ``actions_`` (one None per segment) and ``penalty_``."""
        rate = float(self.rate_hz)
        min_size = frames(self.min_size_s, rate, "min_size_s", 2)
        jump = frames(self.jump_s, rate, "jump_s")
        T = len(Z)
        if self.standardize:
            sd = Z.std(axis=0)
            Z = (Z - Z.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
        algo = rpt.KernelCPD(kernel=self.kernel, min_size=min_size, jump=jump).fit(Z)
        if self.n_bkps is not None:
            n = min(int(self.n_bkps), T // min_size - 1)
            bk = algo.predict(n_bkps=n) if n > 0 else [T]
            self.penalty_ = None
        else:
            pen = float(self.pen) if self.pen is not None else float(self.pen_per_log) * float(np.log(T))
            bk = algo.predict(pen=pen)
            self.penalty_ = pen
        self.segments_: list[Segment] = from_bkps([int(b) for b in bk])
        self.actions_ = [None] * len(self.segments_)
