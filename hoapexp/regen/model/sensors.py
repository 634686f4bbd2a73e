"""The sensory state F predicts: the gyro, and optionally more of what the robot senses (beyond the papers).

Paper 1's Eq 9 writes F over the "sensory state" s_t; both papers use only the gyro. A second-order gyro-only
F predicts the next reading well but drifts when it is rolled out over many steps, since the gyro alone
does not tell how far the torso is tilted, only how fast it turns. ``sensorimotor.sensors`` adds channels:

- ``gyro`` (3): the IMU's angular rate, rad/s (always first; the papers' Gamma is on it, the next channels
  are weighed by ``Predicted`` terms of their own, :mod:`hoapexp.regen.objective`);
- ``tilt`` (2): the torso's roll and pitch, rad (Z-Y-X Euler angles of the base orientation; on the robot
  the attitude estimate its IMU gives);
- ``acc`` (3): the IMU's accelerometer, m/s^2, divided by 10 so that it is of the gyro's size;
- ``yaw`` (1): the torso's heading, rad in (-pi, pi] (Z-Y-X Euler angle), so that F sees where in its
  left-right twist the torso is, which the yaw rate alone does not show. It wraps at +-pi: meant for
  actions that turn less than half a turn in a run (the walk), not for turning on the spot;
- ``angmom`` (3): the whole body's angular momentum about its centre of mass, world axes, kg m^2/s times 3
  (about the gyro's size): MuJoCo's subtree angular momentum of the base body, the quantity Pinocchio checks
  in ``metrics.json``. On the robot it is an estimate from what it senses: it depends on the base's angular
  rate (the gyro), the joint angles and their rates (the encoders) and the orientation, not on the base's
  linear velocity (that term sums to zero about the centre of mass). With a ``Predicted`` term
  on it the optimiser can lower it directly;
- ``vel`` (2): the base's horizontal velocity in its own heading frame (forward, left), m/s times 10: the
  backward difference of the base position over one sample, turned by the torso's heading. It is the
  walk's progress, which a ``Progress`` term pays for (:mod:`hoapexp.regen.objective`). In simulation it
  comes from the base position; on the robot, from leg odometry: the stance foot's position relative to the
  base through the joint angles (forward kinematics), the stance foot told by the foot force sensors.

The state of one sample is the channels concatenated in that order (gyro, then the others as listed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hoapexp.errors import ConfigError, DataError

#: channel -> number of values
WIDTHS = {"gyro": 3, "tilt": 2, "acc": 3, "yaw": 1, "angmom": 3, "vel": 2}
ACC_SCALE = 0.1
ANGMOM_SCALE = 3.0
VEL_SCALE = 10.0


#: what ``sensors`` may hold, in words
SENSORS_ALLOWED = f"a list of distinct channels from {', '.join(WIDTHS)}, with gyro first (e.g. [gyro, tilt])"


def check_sensors(sensors, key: str = "sensorimotor.sensors") -> tuple[str, ...]:
    """The channels as a tuple, gyro first; a ConfigError naming ``key`` for anything else."""
    want = SENSORS_ALLOWED
    if isinstance(sensors, str) or not isinstance(sensors, Sequence) or len(sensors) == 0:
        raise ConfigError(key, sensors, want)
    out = tuple(str(s) for s in sensors)
    if out[0] != "gyro" or len(set(out)) != len(out) or any(s not in WIDTHS for s in out):
        raise ConfigError(key, list(out), want)
    return out


def state_dim(sensors: Sequence[str]) -> int:
    return sum(WIDTHS[s] for s in sensors)


def tilt_from_quat(quat: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions w x y z -> (..., 2) roll and pitch (rad)."""
    w, x, y, z = np.moveaxis(np.asarray(quat, float), -1, 0)
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return np.stack([roll, pitch], axis=-1)


def yaw_from_quat(quat: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions w x y z -> (..., 1) heading (rad)."""
    w, x, y, z = np.moveaxis(np.asarray(quat, float), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))[..., None]


def heading_velocity(base_vel: np.ndarray, base_quat: np.ndarray) -> np.ndarray:
    """(..., 3) world velocity of the base and (..., 4) its orientation w x y z -> (..., 2) its horizontal
    velocity in the heading frame (forward, left)."""
    v = np.asarray(base_vel, float)
    psi = yaw_from_quat(base_quat)[..., 0]
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]], axis=-1)


def backward_velocity(pos: np.ndarray, dt: float) -> np.ndarray:
    """(T, 3) positions sampled every ``dt`` -> (T, 3) backward differences (the first sample: the second's),
    what a controller knows at each sample."""
    p = np.asarray(pos, float)
    v = np.zeros_like(p)
    if len(p) > 1:
        v[1:] = np.diff(p, axis=0) / dt
        v[0] = v[1]
    return v


def sensor_state(
    gyro: np.ndarray, base_quat: np.ndarray, acc: np.ndarray, sensors: Sequence[str],
    angmom: np.ndarray | None = None, base_vel: np.ndarray | None = None,
) -> np.ndarray:
    """The state (..., state_dim) from gyro (..., 3), base_quat (..., 4) w x y z, acc (..., 3), for the
    ``angmom`` channel the angular momentum (..., 3) kg m^2/s and for ``vel`` the base's world velocity
    (..., 3) m/s: works for one observation or a whole recording's arrays alike."""
    for name, value, what in (("angmom", angmom, "the angular momentum at the same samples, e.g. a run's "
                               "extras['angmom']"),
                              ("vel", base_vel, "the base's velocity at the same samples (backward "
                               "differences of its position)")):
        if name in sensors and value is None:
            raise DataError(name, f"is needed by the sensors' {name} channel but was not given",
                            f"pass {what}")
    parts = {"gyro": lambda: np.asarray(gyro, float), "tilt": lambda: tilt_from_quat(base_quat),
             "acc": lambda: ACC_SCALE * np.asarray(acc, float), "yaw": lambda: yaw_from_quat(base_quat),
             "angmom": lambda: ANGMOM_SCALE * np.asarray(angmom, float),
             "vel": lambda: VEL_SCALE * heading_velocity(base_vel, base_quat)}
    return np.concatenate([parts[s]() for s in sensors], axis=-1)


def recording_state(rec, sensors: Sequence[str], angmom: np.ndarray | None = None) -> np.ndarray:
    """(T, state_dim) of a :class:`~hoapexp.data.recording.Recording` (``angmom`` (T, 3): the angular
    momentum at its samples, needed only for the ``angmom`` channel; ``vel`` from its base positions)."""
    vel = backward_velocity(rec.base_pos, rec.dt) if "vel" in sensors else None
    return sensor_state(rec.gyro, rec.base_quat, rec.acc, sensors, angmom, vel)


def observation_state(obs, sensors: Sequence[str], angmom: np.ndarray | None = None,
                      base_vel: np.ndarray | None = None) -> np.ndarray:
    """(state_dim,) of a simulator :class:`~hoapexp.sim.simulator.Observation` (``angmom`` (3,) at the same
    state, needed only for the ``angmom`` channel; ``base_vel`` (3,) the base's velocity, backward
    difference of its position over the last control step, only for ``vel``)."""
    return sensor_state(obs.gyro, obs.base_quat, obs.acc, sensors, angmom, base_vel)
