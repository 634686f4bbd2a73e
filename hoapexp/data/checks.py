"""Checks a Recording must pass before it is segmented, and the safe handling of channels that never change.

A channel that never changes has zero variance: z-scoring would divide by zero. The loaders keep such channels
(a robot recording keeps all 25 joints in canonical order, even a head that never moved) and warn; the
preprocessing stage calls :func:`drop_constant_channels`, which removes them with a warning naming each.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from hoapexp.data.recording import Recording
from hoapexp.errors import DataError

#: relative tolerance of "never changes": std <= tol * max(1, |mean|)
CONSTANT_TOL = 1e-9


def constant_channels(rec: Recording, tol: float = CONSTANT_TOL) -> list[str]:
    """Names of the channels of ``rec.q`` whose values never change (std below ``tol`` times the scale)."""
    q = np.asarray(rec.q, float)
    if q.size == 0:
        return []
    std = q.std(axis=0)
    scale = np.maximum(1.0, np.abs(q.mean(axis=0)))
    return [n for n, s, c in zip(rec.joint_names, std, scale, strict=True) if s <= tol * c]


def check_no_constant_channels(rec: Recording, tol: float = CONSTANT_TOL) -> Recording:
    """Raise :class:`DataError` naming the channels that never change; return ``rec`` otherwise."""
    const = constant_channels(rec, tol)
    if const:
        raise DataError(rec.source, f"{len(const)} channel(s) never change: {', '.join(const)}",
                        "drop them (hoapexp.data.checks.drop_constant_channels) or select other channels")
    return rec


def drop_constant_channels(rec: Recording, tol: float = CONSTANT_TOL, warn: bool = True
                           ) -> tuple[Recording, list[str]]:
    """``rec`` without the channels that never change (q and q_cmd columns), and the dropped names.

    Raises :class:`DataError` when every channel is constant (nothing would be left to segment).
    """
    const = constant_channels(rec, tol)
    if not const:
        return rec, []
    keep = [j for j, n in enumerate(rec.joint_names) if n not in set(const)]
    if not keep:
        raise DataError(rec.source, "every channel is constant: there is no motion to segment")
    if warn:
        warnings.warn(f"{rec.source}: dropping {len(const)} channel(s) that never change: {', '.join(const)}",
                      stacklevel=2)
    q_cmd = None if rec.q_cmd is None else np.asarray(rec.q_cmd)[:, keep]
    out = replace(rec, q=np.asarray(rec.q)[:, keep], q_cmd=q_cmd,
                  joint_names=[rec.joint_names[j] for j in keep])
    return out, const


def check_segmentable(rec: Recording, min_samples: int) -> Recording:
    """Raise :class:`DataError` unless ``rec`` has at least ``min_samples`` samples; return ``rec``.

    Segmenters need several cycles of each behaviour; callers derive ``min_samples`` from their windows.
    """
    T = rec.n_samples
    if T < min_samples:
        raise DataError(rec.source, f"too short to segment: {T} samples ({T * rec.dt:.2f} s), at least "
                        f"{min_samples} ({min_samples * rec.dt:.2f} s) are needed",
                        "use a longer recording or shorter segmenter windows")
    return rec


def check_finite(source: str, X: np.ndarray, names: list[str] | None = None, first_row: int = 0) -> None:
    """Raise :class:`DataError` naming the first channel and row of NaN or infinity in (T, J) ``X``."""
    bad = ~np.isfinite(X)
    if bad.any():
        rows, cols = np.nonzero(bad)
        r = int(rows.min())
        j = int(cols[rows == r].min())
        cname = names[j] if names else f"column {j}"
        raise DataError(source, f"{int(bad.sum())} NaN or infinite value(s); the first in channel '{cname}' "
                        f"at row {r + first_row}", "clean or interpolate the file before loading it")


def fill_missing(source: str, X: np.ndarray, names: list[str] | None = None, max_fraction: float = 0.5
                 ) -> tuple[np.ndarray, int]:
    """Fill NaN entries of (T, J) ``X`` (dropped frames) by linear interpolation in time, per channel, the
    ends by the nearest value; return (filled copy, number of rows that had a NaN).

    Raises :class:`DataError` for infinite values and for a channel more than ``max_fraction`` missing.
    """
    X = np.array(X, dtype=np.float64)
    if np.isinf(X).any():
        r, j = np.argwhere(np.isinf(X))[0]
        cname = names[j] if names else f"column {j}"
        raise DataError(source, f"infinite value in channel '{cname}' at row {r}", "clean the file first")
    nan = np.isnan(X)
    if not nan.any():
        return X, 0
    frac = nan.mean(0)
    if frac.max() > max_fraction:
        j = int(np.argmax(frac))
        cname = names[j] if names else f"column {j}"
        raise DataError(source, f"channel '{cname}' is {frac[j]:.0%} missing (NaN)",
                        "leave it out (data.channels) or give a recording with the channel mostly present")
    t = np.arange(len(X))
    for j in np.flatnonzero(nan.any(0)):
        ok = ~nan[:, j]
        X[~ok, j] = np.interp(t[~ok], t[ok], X[ok, j])
    return X, int(nan.any(1).sum())
