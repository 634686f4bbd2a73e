"""Pick the motion channels of a recording and turn them into the features a reducer sees.

Robot recordings (paper 1 section 4): the 20 motion joints, each z-scored (zero mean, unit variance).
Human motion capture as people prepare it (the ACA/HACA protocol): the joint angles without the root (where
the subject stands and faces is not the posture), in radians, centred but not rescaled (a finger's
wiggle is not worth a knee's swing), optionally as sin/cos pairs or per bone as the rotation's log-map
(a rotation vector), so that an angle wrapping at +-180 degrees is no jump. Angles are read in the unit the
recording gives (``Recording.angle_unit``) and converted to radians here.
"""

from __future__ import annotations

import fnmatch
import logging

import numpy as np
from scipy.spatial.transform import Rotation

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.robot.registry import HOAP2

#: the robot's 20 motion joints of the papers (neck, hands and torso are not used), from its registry
HOAP2_MOTION_JOINTS = list(HOAP2.motion_joints)

#: a channel is constant when its std is at most this times max(1, |mean|)
CONSTANT_TOL = 1e-9

#: the 14 joints of Barbic et al. (2004) and the ACA/HACA protocol (Zhou, De la Torre and Hodgins), by their
#: CMU bone names; a channel belongs to a bone when it is named ``<bone>_<dof>``
ACA_JOINTS = ("lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head", "rhumerus", "rradius",
              "lhumerus", "lradius", "rfemur", "rtibia", "lfemur", "ltibia")

SCALES = ("zscore", "none")
FEATURES = ("angles", "sincos", "quat_log")
log = logging.getLogger("hoapexp")
_UNITS = {"rad": 1.0, "deg": np.pi / 180.0}


def _bone(name: str) -> str:
    return name.rsplit("_", 1)[0] if "_" in name else name


class Preprocessor:
    """Channel selection and features.

    Args:
        channels: channel names to use, in this order; None: every channel of the recording not excluded.
        exclude: glob patterns of channel names to leave out (``root_*``: a CMU subject's place and heading).
        joints: keep only the channels of these bones (``<bone>_<dof>`` names, e.g. :data:`ACA_JOINTS`);
            None: all. A recording whose channels carry no such names keeps all its channels.
        scale: ``zscore`` (every feature to unit variance, paper 1) or ``none`` (centred, in radians).
        features: ``angles`` (the angles themselves), ``sincos`` (sin and cos of each angle) or ``quat_log``
            (for each bone with ``_rx``/``_ry``/``_rz`` channels the log-map of its rotation, a rotation
            vector, with the bone's dofs as Euler angles rz ry rx; other channels as angles).
        unwrap: undo wraps at +-half a turn: a channel that jumps by more than half a turn between two
            samples is continued across the jump (``np.unwrap``).
        drop_constant: drop channels that never change (with a warning naming them) instead of raising.

    Learned: ``channels_`` (input channels kept), ``feature_names_``, ``mean_`` and ``std_`` (per feature),
    ``dropped_`` (constant channels), ``unwrapped_`` (channels that wrapped), ``unit_`` (the recording's angle
    unit), ``unit_scale_`` (radians per unit).
    """

    def __init__(self, channels: list[str] | None = None, exclude: list[str] | tuple[str, ...] = (),
                 joints: list[str] | tuple[str, ...] | None = None, scale: str = "zscore",
                 features: str = "angles", unwrap: bool = False, drop_constant: bool = True):
        self.channels = channels
        self.exclude = exclude
        self.joints = joints
        self.scale = scale
        self.features = features
        self.unwrap = unwrap
        self.drop_constant = drop_constant

    def check_params(self) -> None:
        """Raise :class:`ConfigError` for a bad argument (the runner calls this before any work)."""
        if self.scale not in SCALES:
            raise ConfigError("preprocess.scale", self.scale, " | ".join(SCALES))
        if self.features not in FEATURES:
            raise ConfigError("preprocess.features", self.features, " | ".join(FEATURES))
        if not isinstance(self.unwrap, bool):
            raise ConfigError("preprocess.unwrap", self.unwrap, "true or false")
        for key in ("exclude", "joints"):
            v = getattr(self, key)
            if v is not None and (isinstance(v, str) or not all(isinstance(x, str) for x in v)):
                raise ConfigError(f"preprocess.{key}", v, "a list of names" + (" or null" if key == "joints"
                                                                               else " (may be empty)"))

    # ------------------------------------------------------------------ channels
    def _names(self, rec: Recording) -> list[str]:
        names = list(rec.joint_names) if self.channels is None else list(self.channels)
        names = [n for n in names if not any(fnmatch.fnmatchcase(n, p) for p in self.exclude)]
        if self.joints is not None and any(_bone(n) in self.joints for n in names):
            names = [n for n in names if _bone(n) in self.joints]
        return names

    def _select(self, rec: Recording, names: list[str]) -> np.ndarray:
        missing = [c for c in names if c not in rec.joint_names]
        if missing:
            raise DataError(rec.source, f"{len(missing)} channel(s) not in the recording: "
                            f"{', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}",
                            "choose channels the file has (or channels=None for all)")
        q = np.asarray(rec.q, dtype=np.float64)
        if q.ndim != 2:
            raise DataError(rec.source, f"joint data must be 2-D (samples, channels), got {q.shape}")
        X = q[:, [rec.joint_names.index(c) for c in names]]
        bad = ~np.isfinite(X)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise DataError(rec.source, f"{int(bad.sum())} NaN or infinite values in '{names[c]}' "
                            f"(first at sample {r})", "clean or interpolate the file before loading it")
        return X

    # ------------------------------------------------------------------ features
    def _radians(self, A: np.ndarray) -> np.ndarray:
        A = A * self.unit_scale_
        if self.unwrap:
            A = np.unwrap(A, axis=0)
        return A

    def _features(self, A: np.ndarray) -> np.ndarray:
        """(T, C) angles of ``channels_`` in radians -> (T, F) features."""
        if self.features == "angles":
            return A
        if self.features == "sincos":
            return np.concatenate([np.sin(A), np.cos(A)], axis=1)
        cols = []
        for bone, idx in self._bones:
            if bone is None:
                cols.append(A[:, idx])
            else:
                ang = np.stack([A[:, i] if i is not None else np.zeros(len(A)) for i in idx], 1)
                cols.append(Rotation.from_euler("xyz", ang).as_rotvec())
        return np.concatenate(cols, axis=1)

    def _layout(self) -> tuple[list, list[str]]:
        """For quat_log: (bone, channel indices) groups and the feature names."""
        groups, names, seen = [], [], set()
        for j, c in enumerate(self.channels_):
            b, dof = _bone(c), c.rsplit("_", 1)[-1]
            if dof in ("rx", "ry", "rz") and self.features == "quat_log":
                if b in seen:
                    continue
                seen.add(b)
                idx = [self.channels_.index(f"{b}_{a}") if f"{b}_{a}" in self.channels_ else None
                       for a in ("rx", "ry", "rz")]
                groups.append((b, idx))
                names += [f"{b}_log{a}" for a in "xyz"]
            else:
                groups.append((None, [j]))
                names.append(c)
        if self.features == "sincos":
            names = [f"sin_{c}" for c in self.channels_] + [f"cos_{c}" for c in self.channels_]
        return groups, names

    def fit(self, rec: Recording) -> Preprocessor:
        """Choose channels and learn their features' mean and standard deviation."""
        self.check_params()
        names = self._names(rec)
        if not names:
            raise DataError(rec.source, "no channels selected", "check data.channels and preprocess.exclude")
        X = self._select(rec, names)
        if len(X) < 2:
            raise DataError(rec.source, f"only {len(X)} samples; at least 2 are needed")
        mean, std = X.mean(0), X.std(0)
        const = std <= CONSTANT_TOL * np.maximum(1.0, np.abs(mean))
        self.dropped_ = [n for n, c in zip(names, const, strict=True) if c]
        if self.dropped_:
            if not self.drop_constant:
                raise DataError(rec.source, f"channel(s) never change: {', '.join(self.dropped_)}",
                                "drop them (drop_constant=True) or select other channels")
            if const.all():
                raise DataError(rec.source, "every selected channel is constant: there is no motion")
            # the loader has warned about them; the log says what the features leave out
            log.info("preprocess: %s: dropped %d constant channel(s): %s", rec.source, len(self.dropped_),
                     ", ".join(self.dropped_))
        self.channels_ = [n for n, c in zip(names, const, strict=True) if not c]
        self.unit_ = getattr(rec, "angle_unit", "rad") or "rad"
        if self.unit_ not in _UNITS:
            raise DataError(rec.source, f"angle unit '{self.unit_}' is unknown", "rad or deg")
        self.unit_scale_ = _UNITS[self.unit_]
        X = X[:, ~const]
        turn = 2 * np.pi / self.unit_scale_
        self.unwrapped_ = [n for n, jump in zip(self.channels_, np.abs(np.diff(X, axis=0)).max(0, initial=0),
                                                strict=True) if jump > turn / 2] if self.unwrap else []
        self._bones, self.feature_names_ = self._layout()
        F = self._features(self._radians(X))
        self.mean_ = F.mean(0)
        std = F.std(0)
        self.std_ = np.where(std > 0, std, 1.0) if self.scale == "zscore" else np.ones_like(std)
        return self

    def transform(self, rec: Recording | np.ndarray) -> np.ndarray:
        """A Recording (its channels by name) or a (T, C) array of ``channels_`` in the recording's unit ->
        (T, F) features."""
        if isinstance(rec, Recording):
            X = self._select(rec, self.channels_)
        else:
            X = np.asarray(rec, dtype=np.float64)
            if X.ndim != 2 or X.shape[1] != len(self.channels_):
                raise DataError("preprocess input",
                                f"expected shape (T, {len(self.channels_)}), got {X.shape}")
            if not np.isfinite(X).all():
                raise DataError("preprocess input", "contains NaN or infinite values", "clean the data first")
        return (self._features(self._radians(X)) - self.mean_) / self.std_

    @property
    def invertible(self) -> bool:
        """Whether features map back to angles one to one (``features: angles``)."""
        return self.features == "angles"

    def inverse_transform(self, X: np.ndarray) -> np.ndarray:
        """(T, C) features -> (T, C) angles in the recording's unit (``features: angles`` only)."""
        if not self.invertible:
            raise DataError("inverse_transform", f"features '{self.features}' do not map back to angles",
                            "use preprocess.features=angles")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.channels_):
            raise DataError("inverse_transform input",
                            f"expected shape (T, {len(self.channels_)}), got {X.shape}")
        return (X * self.std_ + self.mean_) / self.unit_scale_
