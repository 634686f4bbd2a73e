"""The Recording: one time series of a robot (or a person) doing things, with optional ground-truth labels.

Every data source yields one. Saved as ``recording.npz`` with the keys of the data-source contract:
``t (T,) q (T, J) q_cmd (T, J) gyro (T, 3) acc (T, 3) base_pos (T, 3) base_quat (T, 4, w x y z)
foot_force (T, 2) labels (T,) label_names joint_names dt``. Channels a source does not have (a CSV of joint
angles has no gyro) are ``None`` in memory and absent from the file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from hoapexp.errors import DataError

#: optional (T, k) channels and their widths (None: any width)
_OPTIONAL = {"q_cmd": None, "gyro": 3, "acc": 3, "base_pos": 3, "base_quat": 4, "foot_force": 2}


@dataclass
class Recording:
    """A multichannel recording.

    Attributes:
        t: (T,) seconds from the start.
        q: (T, J) joint angles in radians (or any channels of a file), column j named ``joint_names[j]``.
        joint_names: J channel names.
        dt: sample period in seconds.
        q_cmd, gyro, acc, base_pos, base_quat, foot_force: optional (T, k) channels (see module doc).
        labels: optional (T,) int behaviour index per sample, -1 where unlabelled.
        label_names: names of the behaviour indices.
        windows: optional annotated transition windows, (window_start, cut, window_end) frames per labelled
            cut: where a person marked that one behaviour gives way to the next.
        angle_unit: the unit of the angles in ``q``: ``rad`` or ``deg``.
        source: where it came from (a file path or a data-source description), used in error messages.
    """

    t: np.ndarray
    q: np.ndarray
    joint_names: list[str]
    dt: float
    q_cmd: np.ndarray | None = None
    gyro: np.ndarray | None = None
    acc: np.ndarray | None = None
    base_pos: np.ndarray | None = None
    base_quat: np.ndarray | None = None
    foot_force: np.ndarray | None = None
    labels: np.ndarray | None = None
    label_names: list[str] | None = None
    windows: list[tuple[int, int, int]] | None = None
    angle_unit: str = "rad"
    source: str = field(default="recording", compare=False)

    # ------------------------------------------------------------------ basic properties
    @property
    def n_samples(self) -> int:
        return int(self.q.shape[0])

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.dt

    def segments_from_labels(self) -> list[tuple[int, int, int]]:
        """Contiguous runs of equal label as (start, end, label), end exclusive; [] when unlabelled."""
        if self.labels is None:
            return []
        lab = np.asarray(self.labels)
        cut = np.flatnonzero(np.diff(lab) != 0) + 1
        starts = np.r_[0, cut]
        ends = np.r_[cut, len(lab)]
        return [(int(a), int(b), int(lab[a])) for a, b in zip(starts, ends, strict=True)]

    def slice(self, start: int, end: int) -> Recording:
        """Samples [start, end) as a new Recording (time restarts at 0)."""
        kw = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == self.n_samples:
                v = v[start:end].copy()
            kw[f.name] = v
        kw["t"] = kw["t"] - kw["t"][0] if len(kw["t"]) else kw["t"]
        if self.windows is not None:
            kw["windows"] = [(a - start, c - start, b - start) for a, c, b in self.windows
                             if start <= c < end]
        return replace(self, **kw)

    # ------------------------------------------------------------------ checks
    def validate(self, min_samples: int = 2) -> Recording:
        """Check shapes and values; raise :class:`DataError` naming the source and the problem."""
        src = self.source
        q = np.asarray(self.q)
        if q.ndim != 2:
            raise DataError(src, f"joint data must be 2-D (samples, channels), got shape {q.shape}")
        T, J = q.shape
        if T == 0:
            raise DataError(src, "the recording is empty (no samples)")
        if len(self.joint_names) != J:
            raise DataError(src, f"{J} channels but {len(self.joint_names)} channel names")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise DataError(src, f"sample period dt={self.dt} must be positive", "set the rate in Hz")
        if T < min_samples:
            raise DataError(src, f"only {T} samples; at least {min_samples} are needed")
        if np.asarray(self.t).shape != (T,):
            raise DataError(src, f"t has shape {np.asarray(self.t).shape}, expected ({T},)")
        for name in ("q",) + tuple(_OPTIONAL):
            self._check_channel(name, T, J)
        if self.angle_unit not in ("rad", "deg"):
            raise DataError(src, f"angle unit '{self.angle_unit}' is not one of rad, deg")
        self._check_labels(T)
        return self

    def _check_channel(self, name: str, T: int, J: int) -> None:
        """A channel (``q`` or an optional one) of shape (T, its width), finite where present."""
        v = getattr(self, name)
        if v is None:
            return
        v = np.asarray(v)
        width = J if name == "q_cmd" else _OPTIONAL.get(name)
        if v.ndim != 2 or v.shape[0] != T or (width is not None and v.shape[1] != width):
            raise DataError(self.source, f"channel '{name}' has shape {v.shape}, expected "
                            f"({T}, {width or 'k'})")
        bad = ~np.isfinite(v)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            cname = self.joint_names[col] if name == "q" else f"{name}[{col}]"
            raise DataError(self.source, f"{int(bad.sum())} NaN or infinite values in '{cname}' (first at "
                            f"sample {row})", "clean or interpolate the file before loading it")

    def _check_labels(self, T: int) -> None:
        """Labels, where present: one per sample, each index with a name."""
        if self.labels is None:
            return
        lab = np.asarray(self.labels)
        if lab.shape != (T,):
            raise DataError(self.source, f"labels have shape {lab.shape}, expected ({T},)")
        names = self.label_names or []
        if lab.max(initial=-1) >= len(names):
            raise DataError(self.source, f"label index {int(lab.max())} has no name ({len(names)} label "
                            "names)")

    def constant_channels(self, tol: float = 1e-12) -> list[str]:
        """Names of channels of ``q`` that never change (zero variance)."""
        std = np.asarray(self.q).std(axis=0)
        return [n for n, s in zip(self.joint_names, std, strict=True) if s <= tol]

    # ------------------------------------------------------------------ file I/O
    def to_arrays(self) -> dict[str, np.ndarray]:
        """The npz contract's keys (absent optional channels are left out)."""
        out: dict[str, np.ndarray] = {
            "t": np.asarray(self.t, float),
            "q": np.asarray(self.q, float),
            "joint_names": np.asarray(self.joint_names, dtype=str),
            "dt": np.asarray(float(self.dt)),
        }
        for name in _OPTIONAL:
            v = getattr(self, name)
            if v is not None:
                out[name] = np.asarray(v, float)
        if self.labels is not None:
            out["labels"] = np.asarray(self.labels, np.int64)
            out["label_names"] = np.asarray(self.label_names or [], dtype=str)
        if self.windows:
            out["windows"] = np.asarray(self.windows, np.int64).reshape(-1, 3)
        if self.angle_unit != "rad":
            out["angle_unit"] = np.asarray(self.angle_unit)
        return out

    def save(self, path: str | os.PathLike) -> Path:
        """Write ``path`` (.npz) atomically: a crash never leaves a half-written file behind."""
        from hoapexp.io import save_npz

        return save_npz(path, **self.to_arrays())

    @classmethod
    def from_arrays(cls, arrays, source: str) -> Recording:
        """Build from a mapping with the npz contract's keys (``q`` and ``dt`` required)."""
        keys = set(arrays.keys())
        for k in ("q", "dt"):
            if k not in keys:
                raise DataError(source, f"missing key '{k}' (found: {', '.join(sorted(keys))})")
        q = np.asarray(arrays["q"], float)
        dt = float(np.asarray(arrays["dt"]))
        T = q.shape[0] if q.ndim else 0
        t = np.asarray(arrays["t"], float) if "t" in keys else np.arange(T) * dt
        names = (
            [str(s) for s in arrays["joint_names"]]
            if "joint_names" in keys
            else [f"ch{j}" for j in range(q.shape[1] if q.ndim == 2 else 0)]
        )
        kw = {k: np.asarray(arrays[k], float) for k in _OPTIONAL if k in keys}
        labels = np.asarray(arrays["labels"], np.int64) if "labels" in keys else None
        label_names = [str(s) for s in arrays["label_names"]] if "label_names" in keys else None
        windows = [tuple(int(v) for v in w) for w in arrays["windows"]] if "windows" in keys else None
        unit = str(arrays["angle_unit"]) if "angle_unit" in keys else "rad"
        return cls(t=t, q=q, joint_names=names, dt=dt, labels=labels, label_names=label_names,
                   windows=windows, angle_unit=unit, source=source, **kw)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Recording:
        """Read a ``.npz`` written by :meth:`save` (or any npz with the contract's keys)."""
        path = Path(path)
        if not path.exists():
            raise DataError(str(path), "file not found")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:  # a truncated or foreign file
            raise DataError(str(path), f"cannot be read as .npz ({type(exc).__name__}: {exc})") from None
        return cls.from_arrays(arrays, source=str(path))
