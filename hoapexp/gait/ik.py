"""Closed-form IK of a leg shaped as HOAP-2's: hip yaw, pitch and roll, knee, ankle pitch and roll.

Chain (robots/hoap2/README.md):
``R_foot = Rz(yaw) Ry(hip_pitch) Rx(hip_roll) Ry(knee + ankle_pitch) Rx(ankle_roll)``; the knee is ``thigh``
below the hip centre, the ankle ``shank`` below the knee, the sole ``ankle_to_sole`` below the ankle.
Seen from the foot, the hip lies in the plane of the ankle-pitch joints, so ankle roll, knee and ankle
pitch follow from the hip position in the foot frame (as in Kajita's leg IK); the hip rotation left over
is split in the contract's order Z-Y-X (yaw, pitch, roll), which the ZYX Euler formula gives exactly.
All functions are vectorised over a leading sample axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the 6 leg joints of one side in IK output order (contract names: joint_1 yaw, 3 pitch, 2 roll, 4, 5, 6)
LEG_JOINT_ORDER = ("joint_1", "joint_3", "joint_2", "joint_4", "joint_5", "joint_6")


@dataclass(frozen=True)
class LegGeometry:
    """Lengths of one leg (m). ``hip_offset`` is the LEFT hip centre in the base frame; right mirrors y."""

    hip_offset: tuple[float, float, float] = (-0.034, 0.039, -0.055)
    thigh: float = 0.100
    shank: float = 0.100
    ankle_to_sole: float = 0.035

    def hip(self, side: str) -> np.ndarray:
        x, y, z = self.hip_offset
        return np.array([x, y if side == "left" else -y, z])


def rot_x(a: np.ndarray) -> np.ndarray:
    """(N,) angles -> (N, 3, 3) rotations about x."""
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def leg_fk(q: np.ndarray, side: str, geom: LegGeometry = LegGeometry()) -> tuple[np.ndarray, np.ndarray]:
    """Sole pose in the base frame from (N, 6) joints in ``LEG_JOINT_ORDER``.

    Returns positions (N, 3) and rotations (N, 3, 3).
    """
    q = np.atleast_2d(np.asarray(q, float))
    yaw, pitch, roll, knee, ap, ar = q.T
    R_hip = rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
    down = np.array([0.0, 0.0, -1.0])
    knee_p = geom.hip(side) + R_hip @ (geom.thigh * down)
    R_shank = R_hip @ rot_y(knee)
    ankle = knee_p + R_shank @ (geom.shank * down)
    R_foot = R_shank @ rot_y(ap) @ rot_x(ar)
    sole = ankle + R_foot @ (geom.ankle_to_sole * down)
    return sole, R_foot


def leg_ik(
    sole_pos: np.ndarray,
    sole_rot: np.ndarray,
    side: str,
    geom: LegGeometry = LegGeometry(),
    knee_min: float = 0.05,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles placing the sole at a pose given in the base frame.

    Args:
        sole_pos: (N, 3) sole-centre positions in the base (pelvis) frame.
        sole_rot: (N, 3, 3) sole orientations in the base frame.
        side: "left" or "right".
        knee_min: the knee is kept at least this bent (rad): a straight knee is singular, and an
            unreachable pose then gets the nearest bent-knee solution instead of NaN.

    Returns:
        q (N, 6) in ``LEG_JOINT_ORDER`` (yaw, hip pitch, hip roll, knee, ankle pitch, ankle roll) and
        reachable (N,) bool: False where the knee had to be clamped.
    """
    p = np.atleast_2d(np.asarray(sole_pos, float))
    R = np.asarray(sole_rot, float).reshape(-1, 3, 3)
    a, b = geom.thigh, geom.shank
    ankle = p + R[:, :, 2] * geom.ankle_to_sole
    # hip centre seen from the ankle, in the foot frame
    r = np.einsum("nji,nj->ni", R, geom.hip(side) - ankle)
    L2 = np.einsum("ni,ni->n", r, r)
    cos_knee = (L2 - a * a - b * b) / (2 * a * b)
    lo = np.cos(np.pi - 1e-3)  # fully folded: never reached by a walking leg
    hi = np.cos(knee_min)
    reachable = (cos_knee <= hi) & (cos_knee >= lo)
    knee = np.arccos(np.clip(cos_knee, lo, hi))
    # the ankle-roll branch within +/- pi/2 (the hip on the sole's side of the ankle when r_z > 0)
    sgn = np.where(r[:, 2] < 0, -1.0, 1.0)
    ankle_roll = np.arctan2(sgn * r[:, 1], sgn * r[:, 2])
    rz = sgn * np.hypot(r[:, 1], r[:, 2])
    ankle_pitch = np.arctan2(-a * np.sin(knee), b + a * np.cos(knee)) - np.arctan2(r[:, 0], rz)
    # what is left for the hip: R_hip = R_foot Rx(-ankle_roll) Ry(-(knee + ankle_pitch))
    Rh = R @ rot_x(-ankle_roll) @ rot_y(-(knee + ankle_pitch))
    yaw = np.arctan2(Rh[:, 1, 0], Rh[:, 0, 0])
    pitch = np.arctan2(-Rh[:, 2, 0], np.hypot(Rh[:, 2, 1], Rh[:, 2, 2]))
    roll = np.arctan2(Rh[:, 2, 1], Rh[:, 2, 2])
    q = np.stack([yaw, pitch, roll, knee, ankle_pitch, ankle_roll], axis=1)
    return q, reachable
