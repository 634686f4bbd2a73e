"""The "same behaviour" threshold read from a recording's own distances: a two-component mixture.

Over-segmented candidates of one recording give many pairs of stretches; some pairs show one behaviour twice
(neighbouring pieces of one walk, a behaviour that comes back), the others two behaviours. Their distances D
(the log of an error ratio, :func:`hoapexp.segment.curves.same_behaviour_distance`) then form two groups: a
low one near 0 (each model explains the other's points about as well as its own) and a high one. A
Gaussian mixture of two components on D over all pairs finds the two groups; the split is where the two
weighted densities cross between the component means (the D at which a pair is as likely one behaviour as
two). Model choice by BIC: when one Gaussian describes the distances as well as two (BIC with its 2 against
5 parameters), the recording shows no such two groups and the split is not used (:func:`mixture_split`
says so, and the caller keeps its fixed ratio).

The fit is plain EM from a deterministic start (the components on the lower and upper halves of the sorted
distances), so the same distances give the same split.
"""

from __future__ import annotations

import numpy as np

#: EM stops when the log-likelihood gains less than this per point, or after MAX_ITER steps
_TOL, _MAX_ITER = 1e-9, 500


def _em2(d: np.ndarray, sd_floor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Two-component 1-D Gaussian mixture by EM: (weights, means, sds, log-likelihood)."""
    x = np.sort(d)
    half = len(x) // 2
    w = np.array([0.5, 0.5])
    mu = np.array([x[:half].mean(), x[half:].mean()])
    sd = np.maximum([x[:half].std(), x[half:].std()], sd_floor)
    ll_old = -np.inf
    for _ in range(_MAX_ITER):
        logp = np.log(w) - np.log(sd) - 0.5 * ((x[:, None] - mu) / sd) ** 2 - 0.5 * np.log(2 * np.pi)
        top = logp.max(1, keepdims=True)
        lse = top[:, 0] + np.log(np.exp(logp - top).sum(1))
        ll = float(lse.sum())
        r = np.exp(logp - lse[:, None])
        nk = np.maximum(r.sum(0), 1e-12)
        w = nk / len(x)
        mu = (r * x[:, None]).sum(0) / nk
        sd = np.maximum(np.sqrt((r * (x[:, None] - mu) ** 2).sum(0) / nk), sd_floor)
        if ll - ll_old < _TOL * len(x):
            break
        ll_old = ll
    order = np.argsort(mu)
    return w[order], mu[order], sd[order], ll


def _crossing(w: np.ndarray, mu: np.ndarray, sd: np.ndarray) -> float:
    """The D between the two means where the weighted densities are equal (the lower component's side of
    the equal-posterior points when the quadratic has two roots between the means)."""
    a = 0.5 / sd[1] ** 2 - 0.5 / sd[0] ** 2
    b = mu[0] / sd[0] ** 2 - mu[1] / sd[1] ** 2
    c = (0.5 * mu[1] ** 2 / sd[1] ** 2 - 0.5 * mu[0] ** 2 / sd[0] ** 2
         + np.log(w[0] / sd[0]) - np.log(w[1] / sd[1]))
    if abs(a) < 1e-12 * max(abs(b), 1e-300):
        roots = [-c / b] if b != 0 else []
    else:
        r = np.roots([a, b, c])
        roots = r.real[np.abs(r.imag) < 1e-12].tolist()
    inside = sorted(r for r in roots if mu[0] <= r <= mu[1])
    return float(inside[0]) if inside else float(0.5 * (mu[0] + mu[1]))


def mixture_split(d: np.ndarray, sd_floor: float = 1e-3) -> dict:
    """The split of the distances ``d`` (1-D, one per pair) by a two-component Gaussian mixture.

    Returns {"split": the D where the components' weighted densities cross (None when BIC prefers one
    component or there are fewer than 6 distances), "two_groups": whether BIC prefers two components,
    "means", "sds", "weights" (lower component first), "bic_one", "bic_two", "n_pairs", "gap_below",
    "gap_above": the split less the largest distance below it and the smallest distance above it less the
    split (how far the nearest pairs lie from the decision)}. ``sd_floor`` keeps a component from
    collapsing onto one repeated value.
    """
    x = np.asarray(d, float).ravel()
    x = x[np.isfinite(x)]
    n = len(x)
    out: dict = {"split": None, "two_groups": False, "means": None, "sds": None, "weights": None,
                 "bic_one": None, "bic_two": None, "n_pairs": n, "gap_below": None, "gap_above": None}
    if n < 6:
        return out
    sd1 = max(float(x.std()), sd_floor)
    ll1 = float(np.sum(-np.log(sd1) - 0.5 * ((x - x.mean()) / sd1) ** 2 - 0.5 * np.log(2 * np.pi)))
    w, mu, sd, ll2 = _em2(x, sd_floor)
    out.update(bic_one=float(-2 * ll1 + 2 * np.log(n)), bic_two=float(-2 * ll2 + 5 * np.log(n)),
               means=mu.tolist(), sds=sd.tolist(), weights=w.tolist())
    out["two_groups"] = bool(out["bic_two"] < out["bic_one"] and mu[1] > mu[0])
    if not out["two_groups"]:
        return out
    split = _crossing(w, mu, sd)
    below, above = x[x < split], x[x >= split]
    out.update(split=split, gap_below=float(split - below.max()) if len(below) else None,
               gap_above=float(above.min() - split) if len(above) else None)
    return out
