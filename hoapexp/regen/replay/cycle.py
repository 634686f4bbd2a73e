"""A new closed curve in the latent space: the action's curve deformed by a Fourier series of the phase.

``z'(theta) = curve(theta) + A b(theta)``, ``b(theta) = [1, cos h theta, sin h theta for h in harmonics]``
(A: (3, B) latent units). An even harmonic changes both steps of a walk's cycle (theta and theta + pi)
alike; the first harmonic changes them oppositely, so that the new cycle can steer, turning a walk that
drifts back on its course. The faster gaits' cycle search (:mod:`hoapexp.regen.optimise.cycle`) finds A;
:func:`deformed` gives the replay that decodes the new curve, which the latent optimiser then follows as it
follows the recorded one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi
import numpy as np

from hoapexp.errors import ConfigError


def check_harmonics(harmonics) -> tuple[int, ...]:
    """The harmonics as a tuple of distinct integers >= 1 (ConfigError otherwise)."""
    want = "a list of distinct integers >= 1 (1: the two steps of a cycle changed oppositely, 2: alike)"
    if isinstance(harmonics, str) or not hasattr(harmonics, "__len__"):
        raise ConfigError("harmonics", harmonics, want)
    out = []
    for h in harmonics:
        if isinstance(h, bool) or not isinstance(h, int | np.integer) or h < 1:
            raise ConfigError("harmonics", list(harmonics), want)
        out.append(int(h))
    if len(set(out)) != len(out):
        raise ConfigError("harmonics", out, want)
    return tuple(out)


@dataclass(frozen=True)
class CycleOffset:
    """The deformation ``A b(theta)`` of a closed latent curve (see the module docstring)."""

    A: np.ndarray
    harmonics: tuple[int, ...] = (1, 2)

    def __post_init__(self):
        h = check_harmonics(self.harmonics)
        A = np.asarray(self.A, float)
        if A.shape != (3, 1 + 2 * len(h)) or not np.isfinite(A).all():
            raise ConfigError("A", A.shape, f"finite (3, {1 + 2 * len(h)}) offsets: one column per basis "
                              "function")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "harmonics", h)

    @classmethod
    def zero(cls, harmonics=(1, 2)) -> CycleOffset:
        return cls(np.zeros((3, 1 + 2 * len(check_harmonics(harmonics)))), harmonics)

    @property
    def n_basis(self) -> int:
        return 1 + 2 * len(self.harmonics)

    def basis(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phases -> (N, B) basis values."""
        th = np.atleast_1d(np.asarray(theta, float))
        cols = [np.ones_like(th)]
        for h in self.harmonics:
            cols += [np.cos(h * th), np.sin(h * th)]
        return np.stack(cols, axis=1)

    def numpy(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phases -> (N, 3) offsets."""
        return self.basis(theta) @ self.A.T

    def casadi(self, theta):
        """A (1, N) row of phases (SX or MX) -> (3, N) offsets."""
        rows = [theta * 0 + 1]  # the constant, as a row of theta's kind
        for h in self.harmonics:
            rows += [casadi.cos(h * theta), casadi.sin(h * theta)]
        return casadi.mtimes(casadi.DM(self.A), casadi.vertcat(*rows))

    def size(self) -> float:
        """The deformation's RMS over the cycle (latent units)."""
        th = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
        return float(np.sqrt(np.mean(np.sum(self.numpy(th) ** 2, axis=1))))

    def describe(self) -> dict:
        return {"A": self.A.tolist(), "harmonics": list(self.harmonics)}


def deformed(replay, offset: CycleOffset | None):
    """The replay whose curve is ``replay``'s deformed by ``offset`` (None: ``replay`` itself)."""
    if offset is None:
        return replay
    return dataclasses.replace(replay, offset=offset)


def followed(replay, theta: np.ndarray, z: np.ndarray, harmonics=(1, 2, 3, 4)) -> CycleOffset:
    """The deformation of ``replay``'s own curve (its ``offset`` left out) that best fits the points a walk
    sent, ``z`` (N, 3) at phases ``theta`` (N,) (least squares on the Fourier basis): the closed curve the
    robot actually followed, where the joint speed limit kept it behind the curve it was sent towards."""
    base = dataclasses.replace(replay, offset=None)
    off = CycleOffset.zero(harmonics)
    th = np.asarray(theta, float)
    Bm = off.basis(th)
    resid = np.asarray(z, float) - base.z_of_theta(th)
    A, *_ = np.linalg.lstsq(Bm, resid, rcond=None)
    return CycleOffset(A.T, off.harmonics)
