"""Cycle length of a (piecewise) periodic sequence, by autocorrelation in windows."""

from __future__ import annotations

import numpy as np

from hoapexp.errors import DataError


def _first_peak(x: np.ndarray, min_lag: int, max_lag: int) -> int | None:
    """Lag of the first clear autocorrelation peak: the first local maximum after the first local minimum
    that rises at least 0.1 above it (the curves of a window need not share a centre, so the
    autocorrelation need not dip below zero)."""
    x = x - x.mean(0)
    var = float((x * x).sum())
    if var <= 0:
        return None
    n = len(x)
    f = np.fft.rfft(x, 2 * n, axis=0)
    ac = np.fft.irfft((f * f.conj()).real.sum(1), 2 * n)[:n] / var
    ac = ac * n / (n - np.arange(n))  # unbiased: long lags are not penalised for overlapping less
    ac = np.convolve(ac, np.ones(5) / 5, mode="same")  # noise makes spurious wiggles
    max_lag = min(max_lag, n // 2)
    k = max(min_lag, 2)
    while k < max_lag - 1 and not (ac[k] <= ac[k - 1] and ac[k] <= ac[k + 1]):
        k += 1
    low = ac[k]
    while k < max_lag - 1:
        k += 1
        if ac[k] >= ac[k - 1] and ac[k] >= ac[k + 1] and ac[k] - low >= 0.1:
            return k
        low = min(low, ac[k])
    return None


def window_periods(Z: np.ndarray, window: int, min_lag: int, max_lag: int
                   ) -> list[tuple[int, int, float | None]]:
    """(start, end, first clear autocorrelation peak in samples, or None) of each half-overlapping window of
    Z (T, d), from the start; the tail after the last whole hop is left out."""
    T = len(Z)
    w = min(window, T)
    out: list[tuple[int, int, float | None]] = []
    for a in range(0, max(T - w, 0) + 1, max(w // 2, 1)):
        pk = _first_peak(Z[a : a + w], min_lag, max_lag)
        out.append((a, a + w, None if pk is None else float(pk)))
    return out


def estimate_period(Z: np.ndarray, window: int = 600, min_lag: int = 5, max_lag: int = 300) -> float:
    """Median cycle length (samples) over half-overlapping windows of Z (T, d).

    Raises DataError when no window shows a clear periodicity (then give n_init explicitly).
    """
    Z = np.asarray(Z, dtype=np.float64)
    T = len(Z)
    lags = [pk for _, _, pk in window_periods(Z, window, min_lag, max_lag) if pk is not None]
    if not lags:
        raise DataError("segmenter input", f"no periodicity found in {T} samples (cycles up to {max_lag} "
                        "samples sought)", "set segmenter.n_init to 1.5-2 cycles explicitly")
    return float(np.median(lags))
