"""A kick from standing: weight onto the support foot, lift and draw the kicking foot back, swing it through
ahead of the support foot, bring it back beside it, put it down, and return the weight to the middle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hoapexp.errors import require
from hoapexp.gait.footsteps import LEFT, RIGHT, Phase, foot_zmp
from hoapexp.gait.swing import waypoint_path


@dataclass(frozen=True)
class KickParams:
    """foot: "left" or "right" (the kicking foot); reach: how far ahead of its start the foot swings (m);
    draw: how far back it is drawn first (m); lift: swing height (m); duration: single support (s);
    shift_time: weight shift onto the support foot and back (s); pause: standing still after (s)."""

    foot: str = "right"
    reach: float = 0.08
    draw: float = 0.03
    lift: float = 0.03
    duration: float = 2.0
    shift_time: float = 1.0
    pause: float = 0.5
    zmp_inset: float = 0.0
    scale: float = 1.0  # the lengths are for the reference leg (hoapexp.gait.body.REFERENCE_LEG), times this

    def validate(self) -> KickParams:
        require(self.foot in ("left", "right"), "kick.foot", self.foot, "'left' or 'right'")
        require(0.05 <= self.reach <= 0.12, "kick.reach", self.reach, "in [0.05, 0.12] m")
        require(0 <= self.draw <= 0.06, "kick.draw", self.draw, "in [0, 0.06] m")
        require(0.02 <= self.lift <= 0.08, "kick.lift", self.lift, "in [0.02, 0.08] m")
        require(0.8 <= self.duration <= 5, "kick.duration", self.duration, "in [0.8, 5] s")
        require(
            self.shift_time > 0 and self.pause >= 0,
            "kick.shift_time/pause",
            (self.shift_time, self.pause),
            "shift_time > 0 and pause >= 0",
        )
        return self

    @property
    def side(self) -> int:
        return LEFT if self.foot == "left" else RIGHT


#: normalised times of the kick waypoints: lift, draw back, strike, back beside, down
KICK_TIMES = np.array([0.0, 0.15, 0.4, 0.55, 0.8, 1.0])


def kick_waypoints(kp: KickParams) -> np.ndarray:
    """(6, 3) waypoints (forward, sideways, height) of the kicking sole relative to its start pose."""
    return np.array(
        [
            [0, 0, 0],
            [0, 0, kp.lift * kp.scale],
            [-kp.draw * kp.scale, 0, kp.lift * kp.scale],
            [kp.reach * kp.scale, 0, kp.lift * kp.scale],
            [0, 0, kp.lift * kp.scale],
            [0, 0, 0],
        ],
        float,
    )


def kick_swing(p0: np.ndarray, s: np.ndarray, kp: KickParams) -> np.ndarray:
    """(M, 4) floor pose and height (x, y, z, yaw) of the kicking sole at normalised times ``s`` (M,)."""
    rel = waypoint_path(kick_waypoints(kp), KICK_TIMES, s)
    x0, y0, yaw = p0
    c, sn = math.cos(yaw), math.sin(yaw)
    return np.column_stack(
        [
            x0 + c * rel[:, 0] - sn * rel[:, 1],
            y0 + sn * rel[:, 0] + c * rel[:, 1],
            rel[:, 2],
            np.full(len(rel), yaw),
        ]
    )


def kick_arm_signal(s: np.ndarray, kp: KickParams) -> np.ndarray:
    """(M,) arm-swing signal during the kick: follows the kicking foot, +1 = left foot fully ahead."""
    rel = waypoint_path(kick_waypoints(kp), KICK_TIMES, s)[:, 0] / (kp.reach * kp.scale)
    return rel if kp.side == LEFT else -rel


def kick_phases(feet: np.ndarray, kp: KickParams, label: str = "kick") -> list[Phase]:
    """Support phases of one kick from standing with the feet (2, 3) side by side."""
    kp.validate()
    feet = np.array(feet, float)
    support = 1 - kp.side
    mid = feet[:, :2].mean(axis=0)
    z = foot_zmp(feet[support], support, kp.zmp_inset * kp.scale)
    phases = [
        Phase("double", kp.shift_time, label, feet, feet, mid, z),
        Phase(
            "single", kp.duration, label, feet, feet, z, z, swing=kp.side, motion="kick", params={"kick": kp}
        ),
        Phase("double", kp.shift_time, label, feet, feet, z, mid),
    ]
    if kp.pause > 0:
        phases.append(Phase("double", kp.pause, label, feet, feet, mid, mid))
    return phases
