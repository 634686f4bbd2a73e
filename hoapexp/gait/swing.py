"""Swing-foot trajectories: a stepping arc and piecewise minimum-jerk paths through waypoints (the kick).

A pose is ``(x, y, yaw)`` on the floor; trajectories return ``(M, 4)`` rows ``(x, y, z, yaw)`` with z the
height of the sole above the floor. Every path starts and ends at rest, so the foot lands without impact.
"""

from __future__ import annotations

import numpy as np

from hoapexp.errors import ConfigError


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk blend 0 -> 1 over s in [0, 1] (zero velocity and acceleration at both ends)."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s * s)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a, float)))


def step_swing(
    p0: np.ndarray, p1: np.ndarray, s: np.ndarray, lift: float = 0.025, hold: float = 0.1
) -> np.ndarray:
    """A step from floor pose ``p0`` (3,) to ``p1`` (3,) over normalised time ``s`` (M,) in [0, 1).

    The foot rises ``lift`` metres (peak at mid-step, sin^2 profile) and moves horizontally only during
    the middle ``1 - 2*hold`` of the step, so it leaves and meets the floor vertically (no toe scuffing).
    """
    if lift < 0.02:
        raise ConfigError("lift", lift, ">= 0.02 m (a lower swing foot scuffs its toes on the floor)")
    if not 0 <= hold < 0.5:
        raise ConfigError("hold", hold, "in [0, 0.5)")
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    s = np.asarray(s, float)
    h = min_jerk((s - hold) / (1 - 2 * hold))[:, None]
    d = p1 - p0
    d[2] = wrap_angle(d[2])
    xy_yaw = p0 + h * d
    z = lift * np.sin(np.pi * np.clip(s, 0, 1)) ** 2
    return np.column_stack([xy_yaw[:, 0], xy_yaw[:, 1], z, xy_yaw[:, 2]])


def waypoint_path(waypoints: np.ndarray, times: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Piecewise minimum-jerk path through ``waypoints`` (K, D) reached at normalised ``times`` (K,).

    ``times`` rise from 0 to 1; the path rests at every waypoint, which suits a kick (draw back, stop,
    strike). Returns (M, D) at normalised times ``s`` (M,).
    """
    w = np.asarray(waypoints, float)
    tk = np.asarray(times, float)
    if w.ndim != 2 or len(tk) != len(w) or len(w) < 2:
        raise ConfigError("waypoints", w.shape, "(K, D) with K >= 2 and one time per waypoint")
    if tk[0] != 0 or tk[-1] != 1 or np.any(np.diff(tk) <= 0):
        raise ConfigError("times", tk.tolist(), "strictly increasing from 0 to 1")
    s = np.clip(np.asarray(s, float), 0, 1)
    seg = np.clip(np.searchsorted(tk, s, side="right") - 1, 0, len(tk) - 2)
    u = (s - tk[seg]) / (tk[seg + 1] - tk[seg])
    h = min_jerk(u)[:, None]
    return w[seg] + h * (w[seg + 1] - w[seg])
