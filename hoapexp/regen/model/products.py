"""Constant-matrix products of the models' CasADi forms, and the BLAS they run on.

The dense (MX) forms of F multiply constant matrices (the fitted weights and centres) with columns of
histories. ``casadi.mtimes`` with CasADi's "classic" BLAS plugin does these products through OpenBLAS;
without it, through CasADi's reference triple loop (the same numbers to rounding).
"""

from __future__ import annotations

import os

import casadi
import numpy as np


def openblas_lib() -> str | None:
    """CasADi's own OpenBLAS (the library behind its "classic" BLAS plugin), or None where absent."""
    d = os.path.dirname(casadi.__file__)
    for name in ("libcasadi-tp-openblas.so.0", "libcasadi-tp-openblas.so"):
        if os.path.exists(os.path.join(d, name)):
            return os.path.join(d, name)
    return None


def blas_plugin() -> str | None:
    """The BLAS plugin that dense MX products of constant matrices use (``casadi.mtimes(A, X, plugin)``):
    "classic" (CasADi's OpenBLAS) where CasADi has it and the library can be linked into compiled code,
    else None (CasADi's reference triple loop). Same products, about 3x faster at F's sizes."""
    if _BLAS:
        return _BLAS[0]
    ok = bool(casadi.has_blas("classic")) and openblas_lib() is not None
    _BLAS.append("classic" if ok else None)
    return _BLAS[0]


_BLAS: list = []


def mm(A: np.ndarray, X):
    """The constant matrix A times X: for MX through :func:`blas_plugin` (dense products)."""
    plugin = blas_plugin() if isinstance(X, casadi.MX) else None
    if plugin:
        return casadi.mtimes(casadi.MX(casadi.DM(A)), X, plugin)
    return casadi.mtimes(casadi.DM(A), X)


def mm2(A: np.ndarray, X, dX):
    """(A X, A dX) from one product of A with the 2N columns [X, dX]: a small BLAS product costs about the
    same for one column as for two, since reading A dominates."""
    n = X.shape[1]
    Y = mm(A, casadi.horzcat(X, dX))
    return Y[:, :n], Y[:, n:]


def cols(v: np.ndarray, n: int) -> casadi.DM:
    """A constant column repeated for N histories."""
    return casadi.repmat(casadi.DM(v), 1, n)
