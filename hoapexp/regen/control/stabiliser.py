"""A feedback stabiliser on the servo targets: the peer a roboticist tries first (beyond the papers).

:class:`GyroFeedback` adds ``gain * gyro[axis]`` to chosen joints' targets every control step, the gyro the
reading at the step's start: ankle roll from the roll rate, hip pitch from the pitch rate, hip yaw from the
yaw rate, on both legs. A key names a joint, or a leg role (``hip_yaw``, ``hip_roll``, ``hip_pitch``,
``knee``, ``ankle_pitch``, ``ankle_roll``: :mod:`hoapexp.gait.body`), which stands for that joint of both
legs of the robot the run is bound to. Any run can carry it (:func:`hoapexp.regen.control.execute.run_policy`,
``stabiliser=``); the walk study runs the stabilised plain replay as a peer of the optimisers, and with
``regen.stabilise_optimisers`` the optimisers' runs carry it too, so that F learns the stabilised loop.
The config group ``stabiliser`` chooses it (``none``, ``gyro_feedback``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from hoapexp.errors import ConfigError, is_number

AXES = {"roll": 0, "pitch": 1, "yaw": 2}


class GyroFeedback:
    """Joint target offsets dq_j = gain_j * gyro[axis_j]. ``gains``: joint name -> {axis: roll | pitch |
    yaw, gain: rad per rad/s}."""

    active = True

    def __init__(self, gains: dict, heading: dict | None = None):
        if not isinstance(gains, Mapping) or not gains:
            raise ConfigError("gains", gains,
                              "a mapping of joint name -> {axis: roll|pitch|yaw, gain: number}")
        self.gains = {}
        for joint, g in gains.items():
            axis = g.get("axis") if isinstance(g, Mapping) else None
            gain = g.get("gain") if isinstance(g, Mapping) else None
            if axis not in AXES or not (is_number(gain) and np.isfinite(gain)):
                raise ConfigError(f"gains.{joint}", g, "{axis: roll|pitch|yaw, gain: a finite number}")
            self.gains[str(joint)] = (AXES[axis], float(gain))
        if heading is not None and not isinstance(heading, Mapping):
            raise ConfigError("heading", heading, "null or a mapping of joint name -> gain (rad per rad)")
        self.heading = {}
        for joint, gain in (heading or {}).items():
            if not (is_number(gain) and np.isfinite(gain)):
                raise ConfigError(f"heading.{joint}", gain, "a finite gain (rad per rad of heading error)")
            self.heading[str(joint)] = float(gain)

    def bind(self, joint_names, roles: Mapping | None = None) -> GyroFeedback:
        """Resolve the joints against a robot's joint order (ConfigError naming an unknown joint); ``roles``:
        leg role -> the robot's joints of that role (left, right), for keys that name a role."""
        names = list(joint_names)
        roles = roles or {}
        self.gains = {j: v for key, v in self.gains.items() for j in roles.get(key, [key])}
        self.heading = {j: v for key, v in self.heading.items() for j in roles.get(key, [key])}
        for key, group in (("gains", self.gains), ("heading", self.heading)):
            unknown = [j for j in group if j not in names]
            if unknown:
                raise ConfigError(f"{key}.{unknown[0]}", unknown[0],
                                  "a joint of the robot: " + ", ".join(names))
        self._hcols = np.array([names.index(j) for j in self.heading], dtype=int)
        self._hk = np.array(list(self.heading.values()), dtype=float)
        self._cols = np.array([names.index(j) for j in self.gains])
        self._axes = np.array([a for a, _ in self.gains.values()])
        self._k = np.array([k for _, k in self.gains.values()])
        self._n = len(names)
        return self

    def offset(self, gyro: np.ndarray, heading_error: float = 0.0) -> np.ndarray:
        """(J,) target offsets for the gyro reading (3,) and the heading error (rad: the torso's yaw less
        the walk's start heading)."""
        out = np.zeros(self._n)
        out[self._cols] = self._k * np.asarray(gyro, float)[self._axes]
        out[self._hcols] += self._hk * float(heading_error)
        return out

    def describe(self) -> dict:
        """JSON-able settings (a stage key, metrics.json)."""
        out = {j: [a, k] for j, (a, k) in self.gains.items()}
        if self.heading:
            out["heading"] = dict(self.heading)
        return out


class NoFeedback:
    """No stabiliser (``stabiliser=none``): runs carry no feedback and the study runs no stabilised peer."""

    active = False

    def bind(self, joint_names, roles=None) -> NoFeedback:
        return self
