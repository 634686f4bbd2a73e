"""The passage between two behaviours, modelled explicitly: the end of one curve, a pause, the start of the
next.

Between behaviour A (its model m_A) and behaviour B (m_B) a stretch X (n, d) is read as three parts: the
points [0, c1) on A's curve, [c1, c2) a pause (a posture standing or drifting slowly: the least-squares
straight line over time through those points, 2 d parameters) and [c2, n) on B's curve. Every (c1, c2),
c1 <= c2, is scored at once from cumulative sums (the line's residual has a closed form), so the best
reading is exact, not searched.

:func:`read_passage` gives the best reading's error (``mse``: the question "is this stretch a passage at
all?") and, given the residual variance ``sigma2`` of the two behaviours' models, the reading chosen by
BIC among "no pause" (c1 = c2: one cut where the two models' errors cross) and "a pause"
(2 d + 1 more parameters: the line and a second boundary),

    cost = SSE / sigma2 + [c2 > c1] (2 d + 1) log n.

The cut then sits at the middle of the pause (where neither behaviour is under way, half-way between the
last of A and the first of B), or at the crossing when there is no pause. Annotators mark the switch
inside the passage in the same way: the point where the subject has stopped doing one thing and not yet
started the next.
"""

from __future__ import annotations

import numpy as np


def _cumsum0(v: np.ndarray) -> np.ndarray:
    return np.concatenate([np.zeros((1,) + v.shape[1:]), np.cumsum(v, 0)])


def _readings(X: np.ndarray, e_before: np.ndarray, e_after: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c1, c2, SSE) of every reading c1 <= c2 of X (n, d): e_before / e_after (n,) the squared errors of
    the two behaviours' models at each point."""
    n = len(X)
    ea = _cumsum0(e_before)
    eb = np.r_[np.cumsum(e_after[::-1])[::-1], 0.0]
    t = np.arange(n, dtype=float)
    sx, sxx, st, stt, stx = (_cumsum0(X), _cumsum0((X * X).sum(1)), _cumsum0(t), _cumsum0(t * t),
                             _cumsum0(t[:, None] * X))
    i, j = np.triu_indices(n + 1)  # c1 = i <= c2 = j
    m = np.maximum(j - i, 1)
    mx, mt = (sx[j] - sx[i]) / m[:, None], (st[j] - st[i]) / m
    vtt = (stt[j] - stt[i]) - m * mt * mt
    ctx = (stx[j] - stx[i]) - m[:, None] * mt[:, None] * mx
    line = (sxx[j] - sxx[i]) - m * (mx * mx).sum(1) - (ctx * ctx).sum(1) / np.maximum(vtt, 1e-12)
    return i, j, ea[i] + np.maximum(line, 0.0) + eb[j]


def read_passage(X: np.ndarray, e_before: np.ndarray, e_after: np.ndarray, sigma2: float | None = None
                 ) -> dict:
    """The reading of X (n, d) as the end of one behaviour, a pause and the start of the next (module doc).

    Returns {"mse": the best reading's squared error per point and coordinate (no penalty), "cut": the
    frame of X where the second behaviour's label starts, "c1", "c2": the pause [c1, c2) of the reading
    BIC chooses (c1 = c2: none), "pause": whether it has one}; without ``sigma2`` the cut is that of the
    best reading without a penalty.
    """
    X = np.asarray(X, float)
    n, d = X.shape
    i, j, sse = _readings(X, np.asarray(e_before, float), np.asarray(e_after, float))
    best = int(np.argmin(sse))
    out = {"mse": float(sse[best] / (n * d))}
    if sigma2 is None:
        c1, c2 = int(i[best]), int(j[best])
    else:
        cost = sse / max(float(sigma2), 1e-300) + np.where(j > i, (2 * d + 1) * np.log(max(n, 2)), 0.0)
        k = int(np.argmin(cost))
        c1, c2 = int(i[k]), int(j[k])
    out.update(c1=c1, c2=c2, pause=c2 > c1, cut=(c1 + c2) // 2)
    return out
