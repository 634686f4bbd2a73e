"""What the robot's joint speed limit allows a faster replay: the servo target rates of the replay's cycle."""

from __future__ import annotations

import numpy as np


def target_rates(replay, n: int = 2001) -> np.ndarray:
    """(n, J) the 1x replay's servo target rates (rad/s) over one cycle of its phase, the robot's joints."""
    th = np.linspace(0.0, 2 * np.pi, n)
    q = replay.targets_from_theta(th)
    return np.gradient(q, th, axis=0) * replay.phase_rate


def followable_speed(replay, max_joint_speed: float) -> float:
    """The largest factor k for which a k-times replay of the same excursions keeps every servo target
    under ``max_joint_speed``: the limit over the 1x replay's peak target rate."""
    peak = float(np.abs(target_rates(replay)).max())
    return float(max_joint_speed) / peak if peak > 0 else float("inf")
