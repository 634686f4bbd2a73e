"""Local time scales: a cycle period per window of the recording, and candidate cuts at each scale.

A recording of people mixes cycles of 0.4 s (jumping jacks) and 3 s (squats); one period for the whole
recording sets every window of the change-point statistics, and a behaviour whose cycle is much shorter or
much longer than that period is cut badly or not at all. Here:

1. :func:`local_periods`: half-overlapping windows, each with its own period (the first clear
   autocorrelation peak of :func:`hoapexp.segment.period._first_peak`, or none where the window shows no
   repeated motion).
2. :func:`ladder`, :meth:`PeriodProfile.scales`: each window's period (the recording's own for a window
   that shows none) rounded to the nearest half octave (``2^(k/2)`` working samples), so that windows whose
   periods differ by less than a factor of about 1.19 share one scale.
3. Candidate cuts at each scale (the curve segmenter's one-cycle statistics with a window, a shortest
   segment and a penalty set by that scale), each kept only where a window that covers it has that scale
   (:meth:`PeriodProfile.scales_at`): a behaviour of long cycles is not cut at the scale of short ones
   met elsewhere in the recording. :func:`union_cuts` unites them; a cut within half a scale of a cut
   already kept (the longer scales first: their statistics average more cycles) is the same cut.
4. :meth:`PeriodProfile.at`: the period of any stretch, the median of the periods of the windows it
   overlaps (the recording's period where none shows one), so that a stretch's shortest behaviour and its
   cut search are set by its own cycle.

The same model comparison as for one scale then tests every candidate (the curve segmenter's neighbour
merging): scales add candidates, they never decide a cut on their own.
"""

from __future__ import annotations

import numpy as np

from hoapexp.segment.period import _first_peak, window_periods


def local_periods(Z: np.ndarray, window: int, min_lag: int, max_lag: int
                  ) -> list[tuple[int, int, float | None]]:
    """(start, end, period in samples or None) of each half-overlapping window of Z (T, d)
    (:func:`~hoapexp.segment.period.window_periods`), and of one more window ending at the recording's end
    where the hops leave a tail."""
    T = len(Z)
    w = min(window, T)
    out = window_periods(Z, window, min_lag, max_lag)
    if out and out[-1][1] < T:  # the tail the hop left out
        pk = _first_peak(Z[T - w:], min_lag, max_lag)
        out.append((T - w, T, None if pk is None else float(pk)))
    return out


def ladder(p: float, floor: float = 2.0) -> float:
    """A period (working samples) rounded to the nearest half octave ``2^(k/2)``, at least ``floor``."""
    return float(2.0 ** (round(2.0 * np.log2(max(p, floor))) / 2.0))


def union_cuts(per_scale: list[tuple[float, list[int]]]) -> list[int]:
    """Cuts of every scale united: ``per_scale`` is [(scale, cuts)] longest scale first; a cut within half
    its own scale of a cut already kept is that cut."""
    kept: list[int] = []
    for scale, cuts in per_scale:
        near = max(scale / 2.0, 1.0)
        for c in cuts:
            if all(abs(c - k) >= near for k in kept):
                kept.append(int(c))
    return sorted(kept)


class PeriodProfile:
    """The local periods of a recording: its windows' (start, end, period or None), and the recording's
    own period for windows (and recordings) that show none."""

    def __init__(self, windows: list[tuple[int, int, float | None]], default: float):
        self.windows = list(windows)
        self.default = float(default)

    def at(self, a: int, b: int) -> float:
        """The period over samples [a, b): the median of the periods of the windows it overlaps (the
        default where none of them shows one)."""
        ps = [p for wa, wb, p in self.windows if wa < b and a < wb and p is not None]
        return float(np.median(ps)) if ps else self.default

    def scales(self) -> list[float]:
        """Every window's period on the half-octave ladder (the default for a window without one), distinct,
        longest first."""
        return sorted({ladder(self.default if p is None else p) for _, _, p in self.windows}
                      or {ladder(self.default)}, reverse=True)

    def scales_at(self, c: int) -> set[float]:
        """The ladder periods of the windows that cover sample c (the default's where none does)."""
        out = {ladder(self.default if p is None else p) for a, b, p in self.windows if a <= c < b}
        return out or {ladder(self.default)}

    def scaled(self, step: int) -> PeriodProfile:
        """The same profile on a grid ``step`` times coarser (block means of ``step`` samples)."""
        return PeriodProfile([(a // step, -(-b // step), None if p is None else p / step)
                              for a, b, p in self.windows], self.default / step)
