"""The passage between two behaviours, modelled explicitly: the end of one curve, a pause, the start of the
next.

Between behaviour A (its model m_A) and behaviour B (m_B) a stretch X (n, d) is read as three parts: the
points [0, c1) on A's curve, [c1, c2) a pause and [c2, n) on B's curve. A pause is a posture that stands,
drifts or sways once (the weight carried back across between a step to one side and a step to the other):
the least-squares quadratic over time through those points (``PAUSE_ORDER``: 3 d parameters). Every
(c1, c2), c1 <= c2, is scored at once from cumulative sums over each start (the quadratic's residual has a
closed form), so the best reading is exact, not searched.

:func:`read_passage` gives the best reading's error (``mse``: the question "is this stretch a passage at
all?") and, given the residual variance ``sigma2`` of the two behaviours' models, the reading chosen by
BIC among "no pause" (c1 = c2: one cut where the two models' errors cross) and "a pause"
(3 d + 1 more parameters: the quadratic and a second boundary),

    cost = SSE / sigma2 + [c2 > c1] (3 d + 1) log n.

The cut then sits at the middle of the pause (where neither behaviour is under way, half-way between the
last of A and the first of B), or at the crossing when there is no pause. Annotators mark the switch
inside the passage in the same way: the point where the subject has stopped doing one thing and not yet
started the next.

``order`` sets the pause's polynomial order (2 by default: ``PAUSE_ORDER``; 1, a straight line: a posture
standing or drifting, 2 d parameters). The curve segmenter asks its transition test with the quadratic and
places its cuts (``placement=passage``) at the middle of a straight-line pause: on the labelled human
recordings the quadratic, which also absorbs the first or last moments of a behaviour into the pause, puts
those cuts farther from the annotators' (``docs/recognition.md``).
"""

from __future__ import annotations

import numpy as np

#: the pause's polynomial order in time: 2 (a posture that stands, drifts or sways once)
PAUSE_ORDER = 2


def _cumsum0(v: np.ndarray) -> np.ndarray:
    return np.concatenate([np.zeros((1,) + v.shape[1:]), np.cumsum(v, 0)])


def _pause_sse(X: np.ndarray, order: int) -> np.ndarray:
    """(n + 1, n + 1) residual sum of squares of the least-squares polynomial of ``order`` over time through
    X[i:j] (zero for j - i <= order + 1): per start i, cumulative sums of the normal equations in time local
    to i."""
    n = len(X)
    t = np.arange(n, dtype=float)
    u = (t[None, :] - np.arange(n + 1, dtype=float)[:, None]) / max(n, 1)  # (start, point), local time
    on = u >= 0
    phi = np.stack([np.where(on, u**k, 0.0) for k in range(order + 1)], -1)  # (n + 1, n, k)
    G = np.cumsum(phi[..., :, None] * phi[..., None, :], 1)  # sums over [i, j): index j - 1
    B = np.cumsum(phi[..., :, None] * X[None, :, None, :], 1)
    xx = np.cumsum(np.where(on, (X * X).sum(1)[None, :], 0.0), 1)
    fit = np.linalg.pinv(G, rcond=1e-10) @ B
    out = np.zeros((n + 1, n + 1))
    out[:, 1:] = np.maximum(xx - (B * fit).sum((-1, -2)), 0.0)
    return out


def _readings(X: np.ndarray, e_before: np.ndarray, e_after: np.ndarray, order: int = PAUSE_ORDER
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c1, c2, SSE) of every reading c1 <= c2 of X (n, d): e_before / e_after (n,) the squared errors of
    the two behaviours' models at each point."""
    n = len(X)
    ea = _cumsum0(e_before)
    eb = np.r_[np.cumsum(e_after[::-1])[::-1], 0.0]
    i, j = np.triu_indices(n + 1)  # c1 = i <= c2 = j
    return i, j, ea[i] + _pause_sse(X, order)[i, j] + eb[j]


def read_passage(X: np.ndarray, e_before: np.ndarray, e_after: np.ndarray, sigma2: float | None = None,
                 order: int = PAUSE_ORDER) -> dict:
    """The reading of X (n, d) as the end of one behaviour, a pause and the start of the next (module doc).

    Returns {"mse": the best reading's squared error per point and coordinate (no penalty), "cut": the
    frame of X where the second behaviour's label starts, "c1", "c2": the pause [c1, c2) of the reading
    BIC chooses (c1 = c2: none), "pause": whether it has one}; without ``sigma2`` the cut is that of the
    best reading without a penalty.
    """
    X = np.asarray(X, float)
    n, d = X.shape
    i, j, sse = _readings(X, np.asarray(e_before, float), np.asarray(e_after, float), order)
    best = int(np.argmin(sse))
    out = {"mse": float(sse[best] / (n * d))}
    if sigma2 is None:
        c1, c2 = int(i[best]), int(j[best])
    else:
        extra = ((order + 1) * d + 1) * np.log(max(n, 2))
        cost = sse / max(float(sigma2), 1e-300) + np.where(j > i, extra, 0.0)
        k = int(np.argmin(cost))
        c1, c2 = int(i[k]), int(j[k])
    out.update(c1=c1, c2=c2, pause=c2 > c1, cut=(c1 + c2) // 2)
    return out
