"""Atomic writers for run outputs: a crash never leaves a half-written file in a run folder."""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            write(f)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating | float):
        v = float(x)
        return v if np.isfinite(v) else None
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path: str | os.PathLike, data: dict) -> Path:
    """JSON with numpy values made plain (NaN and inf become null)."""
    return _atomic(Path(path), lambda f: json.dump(_jsonable(data), f, indent=2))


def write_csv(path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    def w(f):
        wr = csv.writer(f)
        wr.writerow(header)
        wr.writerows(rows)

    return _atomic(Path(path), w)


def save_npz(path: str | os.PathLike, **arrays) -> Path:
    """``np.savez`` written atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.stem, suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez(tmp, **arrays)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


# the packages whose versions change a run's figures (MuJoCo's contact solver, above all: a MuJoCo upgrade
# moves every simulated walk)
_VERSIONED = ("hoapexp", "mujoco", "pin", "casadi", "torch", "numpy", "scipy", "scikit-learn")


def versions() -> dict[str, str | None]:
    """The installed versions of the packages a run's figures depend on (None: not installed), for
    ``metrics.json``: runs compare only where these agree."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in _VERSIONED:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out
