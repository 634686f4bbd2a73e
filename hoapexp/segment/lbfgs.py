"""A small full-batch L-BFGS (two-loop recursion, backtracking Armijo line search) for tiny problems.

Written for the 41 weights of a CNLPCA net, trained thousands of times in a segmentation: at that size the
bookkeeping of a general solver (scipy's L-BFGS-B) costs more than the loss and gradient themselves, and this
one keeps its own work per iteration to a few small vector products.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np


def lbfgs(
    fg: Callable[[np.ndarray], tuple[float, np.ndarray]],
    x0: np.ndarray,
    max_iter: int = 100,
    memory: int = 10,
    gtol: float = 1e-9,
    ftol: float = 1e-12,
) -> tuple[np.ndarray, float, int]:
    """Minimise f from x0; ``fg(x) -> (f, grad)``. Returns (x, f, iterations done)."""
    x = np.array(x0, dtype=np.float64)
    f, g = fg(x)
    mem: deque[tuple[np.ndarray, np.ndarray, float]] = deque(maxlen=memory)
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 (it is returned)
        if np.max(np.abs(g)) < gtol:
            it -= 1
            break
        d = _direction(g, mem)
        gd = float(g @ d)
        if gd >= 0:  # not a descent direction: forget the curvature pairs and follow the gradient
            mem.clear()
            d = -g * min(1.0, 1.0 / max(float(np.sum(np.abs(g))), 1e-12))
            gd = float(g @ d)
        step = _line_search(fg, x, f, d, gd)
        if step is None:
            break  # no decrease along d: at a minimum to working precision
        x_new, f_new, g_new = step
        s, y = x_new - x, g_new - g
        sy = float(s @ y)
        if sy > 1e-12 * float(y @ y):
            mem.append((s, y, 1.0 / sy))
        converged = f - f_new <= ftol * max(abs(f), abs(f_new), 1.0)
        x, f, g = x_new, f_new, g_new
        if converged:
            break
    return x, float(f), it


def _direction(g: np.ndarray, mem: deque) -> np.ndarray:
    """The two-loop recursion: d = -H g from the stored curvature pairs (s, y, 1 / s.y)."""
    q = g.copy()
    alphas = []
    for s, y, rho in reversed(mem):
        a = rho * float(s @ q)
        q -= a * y
        alphas.append(a)
    if mem:
        s, y, _ = mem[-1]
        q *= float(s @ y) / float(y @ y)
    else:
        q *= min(1.0, 1.0 / max(float(np.sum(np.abs(g))), 1e-12))
    for (s, y, rho), a in zip(mem, reversed(alphas), strict=True):
        b = rho * float(y @ q)
        q += (a - b) * s
    return -q


def _line_search(fg, x: np.ndarray, f: float, d: np.ndarray, gd: float
                 ) -> tuple[np.ndarray, float, np.ndarray] | None:
    """Backtracking from a unit step until Armijo's condition holds: (x, f, grad) there, or None after 30
    halvings."""
    t = 1.0
    for _ in range(30):
        x_new = x + t * d
        f_new, g_new = fg(x_new)
        if np.isfinite(f_new) and f_new <= f + 1e-4 * t * gd:
            return x_new, f_new, g_new
        t *= 0.5
    return None
