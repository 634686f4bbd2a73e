"""Users' own recordings as a :class:`Recording`: ``.npz``, ``.csv``, ``.npy`` and CMU ``.asf``/``.amc``.

Formats:
- ``.npz``: our own (:meth:`Recording.save`); ``rate_hz``, when given, must agree with its ``dt``.
- ``.csv``: a header of channel names, one row per sample. Optional columns: ``t`` (seconds; sets the rate,
  which must then be uniform) and ``label`` (label names, or integers with -1 or an empty cell for
  unlabelled). Without ``t``, ``rate_hz`` is required.
- ``.npy``: a (T, channels) array; ``rate_hz`` is required. It has no channel names: ``channels`` names its
  columns (one name per column), else they are the robot's joints when ``robot`` is given, else ``ch0..``.
- ``.amc``: CMU motion capture, with its ``.asf`` skeleton beside it (``86.asf`` for ``86_01.amc``, or
  ``asf=PATH``). Channels ``<bone>_<dof>`` in radians, 120 Hz unless ``rate_hz`` says otherwise. The root's
  translation (metres) and orientation go to ``base_pos`` and ``base_quat``, not into ``q``: they say where
  the subject is in the room, not its posture.

For the named formats ``channels`` selects (and orders) channels by name. ``labels`` is a CSV of
``start,end,label`` rows (frames, 0-based, end exclusive) that replaces any labels of the file; label names
are numbered in order of first appearance, frames no row covers are -1.

Channels that never change are kept and warned about by default (``on_constant="warn"``); the preprocessing
drops them with a warning (:func:`hoapexp.data.checks.drop_constant_channels`). ``on_constant="error"``
raises, ``"drop"`` drops them here.

Dropped frames (NaN cells or rows of a ``.csv`` or ``.npy``) are filled by linear interpolation in time,
with a warning that counts them (``missing="interpolate"``, the default; a channel more than half missing
is an error); ``missing="error"`` refuses them. ``angle_unit`` says what the angles are in: ``rad``, ``deg``
or ``auto`` (the default: degrees when any value exceeds 2 pi in magnitude, which angles in radians never do
short of a wrap; ``.amc`` and ``.npz`` files say it themselves). ``windows`` is an optional CSV of the
annotators' transition windows (``trial,segment,label,window_start,cut,window_end``, frames; the rows of the
trial named like the file, ``86_02`` for ``86_02.csv``, or every row when there is no ``trial`` column).
Every problem raises one :class:`DataError` naming the file.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from hoapexp.data.amc import find_asf, read_amc, read_asf
from hoapexp.data.checks import (
    check_finite,
    check_no_constant_channels,
    constant_channels,
    drop_constant_channels,
    fill_missing,
)
from hoapexp.data.labels import parse_label_column, read_labels_csv, read_windows_csv, write_labels_csv
from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError, is_names, is_path, require, require_number
from hoapexp.io import write_csv

__all__ = ["FileSource", "SUPPORTED", "read_labels_csv", "write_csv_recording", "write_labels_csv"]

SUPPORTED = (".npz", ".csv", ".npy", ".amc")
CMU_RATE_HZ = 120.0
_ON_CONSTANT = ("warn", "error", "drop", "keep")
_MISSING = ("interpolate", "error")
_UNITS = ("auto", "rad", "deg")


def robot_joints(robot: str) -> tuple[list[str], list[str]]:
    """The robot's canonical joints and its motion joints, from the robot registry."""
    from hoapexp.robot.registry import get_robot

    spec = get_robot(robot)
    return list(spec.joints), list(spec.motion_joints)


class FileSource:
    """A recording read from a file (see the module doc for the formats).

    Args:
        path: the file (.npz, .csv, .npy or .amc).
        rate_hz: sample rate; required for .npy and for .csv without a ``t`` column.
        labels: optional CSV of ``start,end,label`` rows.
        channels: names of the channels to keep, in this order (.npy: the names of its columns).
        robot: a robot name (``hoap2``): the channels must then be its 25 joints or its 20 motion joints.
        asf: the skeleton of an .amc when it is not beside it.
        on_constant: what to do with channels that never change: warn | error | drop | keep.
        missing: what to do with NaN samples (dropped frames): interpolate | error.
        angle_unit: the unit of the angles: auto | rad | deg (see the module doc).
        windows: optional CSV of annotated transition windows (see the module doc).
    """

    def __init__(self, path: str, rate_hz: float | None = None, labels: str | None = None,
                 channels: list[str] | None = None, robot: str | None = None, asf: str | None = None,
                 on_constant: str = "warn", missing: str = "interpolate", angle_unit: str = "auto",
                 windows: str | None = None):
        self.path = path
        self.rate_hz = rate_hz
        self.labels = labels
        self.channels = channels
        self.robot = robot
        self.asf = asf
        self.on_constant = on_constant
        self.missing = missing
        self.angle_unit = angle_unit
        self.windows = windows

    def check_params(self) -> None:
        """Raise :class:`ConfigError` for a bad argument, its type or its value (nothing is read)."""
        require(is_path(self.path), "path", self.path, "the recording: a file path ending in "
                + ", ".join(SUPPORTED))
        if self.rate_hz is not None:
            require_number("rate_hz", self.rate_hz, "a positive number of samples per second (or null: "
                           "read from the file)", low=0.0)
            require(self.rate_hz > 0, "rate_hz", self.rate_hz, "a positive number of samples per second")
        for key, what in (("labels", "a CSV of start,end,label rows"),
                          ("asf", "the .asf skeleton of an .amc"),
                          ("windows", "a CSV of trial,segment,label,window_start,cut,window_end rows")):
            value = getattr(self, key)
            require(value is None or is_path(value), key, value, f"null or a file path: {what}")
        if self.channels is not None:
            require(is_names(self.channels) and len(self.channels) > 0, "channels", self.channels,
                    "null or a list of channel names, e.g. data.channels=[lleg_joint_1,lleg_joint_2]")
            dup = sorted({str(c) for c in self.channels if list(self.channels).count(c) > 1})
            require(not dup, "channels", self.channels, f"each channel once (repeated: {', '.join(dup)})")
        if self.robot is not None:
            from hoapexp.robot.registry import ROBOTS

            require(isinstance(self.robot, str) and self.robot in ROBOTS, "robot", self.robot,
                    "null or a robot name: " + ", ".join(sorted(ROBOTS)))
        for key, allowed in (("on_constant", _ON_CONSTANT), ("missing", _MISSING), ("angle_unit", _UNITS)):
            value = getattr(self, key)
            require(isinstance(value, str) and value in allowed, key, value, " | ".join(allowed))

    def load(self) -> Recording:
        """Read, check and return the Recording; raise :class:`DataError` naming the file on bad input."""
        try:
            self.check_params()
        except ConfigError as exc:  # called on its own, outside the runner: name the group too
            raise ConfigError(f"data.{exc.key}", exc.value, exc.allowed) from None
        path = Path(str(self.path)).expanduser().absolute()  # errors name the file as found
        src = str(path)
        ext = path.suffix.lower()
        if ext not in SUPPORTED:
            hint = "an .asf holds only the skeleton: pass the .amc" if ext == ".asf" else ""
            raise DataError(src, f"unknown file type '{ext or '(none)'}'; supported: {', '.join(SUPPORTED)}",
                            hint)
        if not path.is_file():
            raise DataError(src, "file not found" if not path.exists() else "not a file")
        if path.stat().st_size == 0:
            raise DataError(src, "the file is empty")
        rec = {".npz": self._npz, ".csv": self._csv, ".npy": self._npy, ".amc": self._amc}[ext](path)
        rec = self._select(rec)
        if self.robot is not None:
            rec = self._match_robot(rec)
        if self.labels is not None:
            lab, names = read_labels_csv(self.labels, rec.n_samples)
            rec = replace(rec, labels=lab, label_names=names)
        if self.windows is not None:
            rec = replace(rec, windows=read_windows_csv(self.windows, path.stem, rec.n_samples))
        if ext in (".csv", ".npy"):
            rec = replace(rec, angle_unit=self._unit(rec))
        rec.validate()
        return self._constant(rec)

    def _unit(self, rec: Recording) -> str:
        if self.angle_unit != "auto":
            return self.angle_unit
        return "deg" if float(np.abs(rec.q).max(initial=0.0)) > 2 * np.pi else "rad"

    def _fill(self, src: str, X: np.ndarray, names: list[str] | None = None) -> np.ndarray:
        """NaN samples interpolated (with a warning) or refused, as ``missing`` says."""
        if self.missing == "error":
            check_finite(src, X, names)
            return X
        X, rows = fill_missing(src, X, names)
        if rows:
            warnings.warn(f"{src}: {rows} sample(s) with missing (NaN) values filled by linear "
                          "interpolation", stacklevel=4)
        return X

    # ------------------------------------------------------------------ formats
    def _npz(self, path: Path) -> Recording:
        rec = Recording.load(path)
        if self.rate_hz is not None and abs(rec.rate_hz - self.rate_hz) > 1e-3 * self.rate_hz:
            raise DataError(str(path), f"rate_hz={self.rate_hz} disagrees with the file's {rec.rate_hz:g} Hz",
                            "leave rate_hz unset for .npz files")
        return rec

    def _csv(self, path: Path) -> Recording:
        src = str(path)
        header, body = _csv_table(src, path)
        cols = [c for c in header if c not in ("t", "label")]
        if not cols:
            raise DataError(src, "no data columns (only t/label)")
        X = self._fill(src, _csv_values(src, body, [header.index(c) for c in cols], cols), cols)
        t = None
        if "t" in header:
            j = header.index("t")
            try:
                t = np.array([float(r[j]) for r in body])
            except ValueError:
                raise DataError(src, "the 't' column holds a value that is not a number") from None
        dt = self._dt_from(src, t)
        labels, label_names = None, None
        if "label" in header:
            labels, label_names = parse_label_column(src, [r[header.index("label")].strip() for r in body])
        t = np.arange(len(X)) * dt if t is None else t - t[0]
        return Recording(t=t, q=X, joint_names=cols, dt=dt, labels=labels, label_names=label_names,
                         source=src)

    def _npy(self, path: Path) -> Recording:
        src = str(path)
        try:
            X = np.load(path, allow_pickle=False)
        except Exception as exc:
            raise DataError(src, f"cannot be read as .npy ({type(exc).__name__}: {exc})") from None
        if X.ndim == 1:
            X = X[:, None]
        if X.ndim != 2 or not np.issubdtype(X.dtype, np.number):
            raise DataError(src, f"expected a numeric (samples, channels) array, got {X.dtype} {X.shape}")
        if X.shape[0] == 0:
            raise DataError(src, "the array has no samples")
        X = self._fill(src, X.astype(float))
        dt = self._dt_from(src, None)
        J = X.shape[1]
        if self.channels is not None:
            if len(self.channels) != J:
                raise DataError(src, f"{J} columns but {len(self.channels)} channel names given")
            names = [str(c) for c in self.channels]
        elif self.robot is not None:
            names = _robot_names_for(src, self.robot, J)
        else:
            names = [f"ch{j}" for j in range(J)]
        return Recording(t=np.arange(len(X)) * dt, q=X, joint_names=names, dt=dt, source=src)

    def _amc(self, path: Path) -> Recording:
        asf = Path(self.asf) if self.asf is not None else find_asf(path)
        motion = read_amc(path, read_asf(asf))
        rate = float(self.rate_hz) if self.rate_hz is not None else CMU_RATE_HZ
        T = len(motion.angles)
        return Recording(t=np.arange(T) / rate, q=motion.angles, joint_names=motion.names, dt=1.0 / rate,
                         base_pos=motion.root_pos, base_quat=motion.root_quat, source=str(path))

    # ------------------------------------------------------------------ steps
    def _dt_from(self, src: str, t: np.ndarray | None) -> float:
        if t is None:
            if self.rate_hz is None:
                hint = "set data.rate_hz" + (" (or add a 't' column)" if src.lower().endswith(".csv") else "")
                raise DataError(src, "the sample rate is unknown", hint)
            return 1.0 / float(self.rate_hz)
        check_finite(src, t[:, None], ["t"])
        d = np.diff(t)
        if len(d) == 0:
            if self.rate_hz is None:
                raise DataError(src, "one sample: the rate cannot be read from 't'", "pass rate_hz")
            return 1.0 / float(self.rate_hz)
        dt = float(np.median(d))
        if dt <= 0 or np.any(d <= 0) or np.max(np.abs(d - dt)) > 0.01 * dt:
            raise DataError(src, "the 't' column is not increasing at a uniform rate",
                            "resample the file to a uniform rate")
        if self.rate_hz is not None and abs(1.0 / dt - self.rate_hz) > 0.01 * self.rate_hz:
            raise DataError(src, f"rate_hz={self.rate_hz} disagrees with the 't' column ({1.0 / dt:g} Hz)")
        return dt

    def _select(self, rec: Recording) -> Recording:
        if self.channels is None or Path(rec.source).suffix.lower() == ".npy":
            return rec
        wanted = [str(c) for c in self.channels]
        missing = [c for c in wanted if c not in rec.joint_names]
        if missing:
            raise DataError(rec.source, f"channel(s) not in the file: {', '.join(missing)}",
                            f"available: {', '.join(rec.joint_names)}")
        return _take(rec, [rec.joint_names.index(c) for c in wanted], wanted)

    def _match_robot(self, rec: Recording) -> Recording:
        joints, motion = robot_joints(self.robot)
        names = rec.joint_names
        known = [n for n in names if n in joints]
        J = len(names)
        if not known:  # generic names (ch0.., a CSV of numbered columns): the columns are the joints in order
            return replace(rec, joint_names=_robot_names_for(rec.source, self.robot, J))
        unknown = [n for n in names if n not in joints]
        if unknown:
            raise DataError(rec.source, f"channel(s) that are not joints of robot '{self.robot}': "
                            f"{', '.join(unknown)}")
        for full in (joints, motion):
            if set(names) == set(full):
                return _take(rec, [names.index(n) for n in full], list(full))
        missing = [n for n in motion if n not in names] or [n for n in joints if n not in names]
        raise DataError(rec.source, f"{J} channels do not match robot '{self.robot}': it needs its "
                        f"{len(joints)} joints or its {len(motion)} motion joints",
                        f"missing: {', '.join(missing)}")

    def _constant(self, rec: Recording) -> Recording:
        if self.on_constant == "keep":
            return rec
        if self.on_constant == "error":
            return check_no_constant_channels(rec)
        if self.on_constant == "drop":
            return drop_constant_channels(rec)[0]
        const = constant_channels(rec)
        if const:
            warnings.warn(f"{rec.source}: {len(const)} channel(s) never change: {', '.join(const)} (the "
                          "preprocessing drops them)", stacklevel=3)
        return rec


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _robot_names_for(src: str, robot: str, J: int) -> list[str]:
    joints, motion = robot_joints(robot)
    for full in (joints, motion):
        if J == len(full):
            return list(full)
    raise DataError(src, f"{J} channels do not match robot '{robot}': it has {len(joints)} joints, "
                    f"{len(motion)} of them motion joints", "give one column per joint, in canonical order")


def _take(rec: Recording, idx: list[int], names: list[str]) -> Recording:
    q_cmd = None if rec.q_cmd is None else np.asarray(rec.q_cmd)[:, idx]
    return replace(rec, q=np.asarray(rec.q)[:, idx], q_cmd=q_cmd, joint_names=names)


def write_csv_recording(rec: Recording, path: str, with_time: bool = True) -> Path:
    """Write ``rec.q`` in the CSV format of :class:`FileSource` (``t``, channels, ``label``), atomically."""
    header = (["t"] if with_time else []) + list(rec.joint_names)
    lab_names = None
    if rec.labels is not None:
        header.append("label")
        lab_names = rec.label_names or []
    rows = []
    for i in range(rec.n_samples):
        row = ([repr(float(rec.t[i]))] if with_time else []) + [repr(float(v)) for v in rec.q[i]]
        if lab_names is not None:
            k = int(rec.labels[i])
            row.append(lab_names[k] if k >= 0 else "")
        rows.append(row)
    return write_csv(path, header, rows)



def _csv_table(src: str, path: Path) -> tuple[list[str], list[list[str]]]:
    """The header and the data rows of a .csv (blank lines left out), each row as wide as the header."""
    with open(path, newline="", errors="replace") as f:
        rows = list(csv.reader(f))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise DataError(src, "the file is empty")
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    if not body:
        raise DataError(src, "a header but no data rows")
    if _is_number(header[0]):
        raise DataError(src, "the first line is numbers, not a header of channel names",
                        "add a header line of channel names")
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise DataError(src, f"repeated column names in the header: {', '.join(dup)}")
    for i, r in enumerate(body):
        if len(r) != len(header):
            raise DataError(src, f"line {i + 2} has {len(r)} fields, the header has {len(header)}")
    return header, body


def _csv_values(src: str, body: list[list[str]], idx: list[int], cols: list[str]) -> np.ndarray:
    """(rows, columns idx) of the data rows as numbers; an empty cell is NaN."""
    X = np.empty((len(body), len(cols)))
    for i, r in enumerate(body):
        for k, j in enumerate(idx):
            cell = r[j].strip()
            try:
                X[i, k] = float(cell) if cell else np.nan
            except ValueError:
                raise DataError(src, f"line {i + 2}, column '{cols[k]}': '{cell}' is not a number") from None
    return X
