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


def reacher(replay, joint_step: float, iterations: int = 20):
    """``reach(z_prev, z_target) -> z``: the point of the segment from ``z_prev`` towards ``z_target`` (latent
    points, (3,)) farthest along it whose decoded joints move at most ``joint_step`` (rad) from those of
    ``z_prev`` and stay within their ranges (bisection on the fraction; ``z_prev`` itself where no step is
    possible)."""
    lo, hi = replay.channel_limits()

    def joints(z):
        return replay.pipeline.decode(np.asarray(z, float)[None])[0]

    def reach(z_prev, z_target):
        z_prev, z_target = np.asarray(z_prev, float), np.asarray(z_target, float)
        q0 = joints(z_prev)

        def ok(a):
            q = joints(z_prev + a * (z_target - z_prev))
            return np.max(np.abs(q - q0)) <= joint_step and np.all(q >= lo) and np.all(q <= hi)

        if ok(1.0):
            return z_target.copy()
        a_lo, a_hi = 0.0, 1.0
        for _ in range(iterations):
            mid = 0.5 * (a_lo + a_hi)
            a_lo, a_hi = (mid, a_hi) if ok(mid) else (a_lo, mid)
        return z_prev + a_lo * (z_target - z_prev)

    return reach
