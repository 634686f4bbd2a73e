"""Figures of a Recording: joint angles and gyro over time banded by behaviour; the base path from above."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hoapexp.data.recording import Recording  # noqa: E402
from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.plots.colours import UNLABELLED, behaviour_colours  # noqa: E402


def _colour(rec: Recording, k: int):
    """The colour of label ``k`` of ``rec`` (:mod:`hoapexp.plots.colours`), grey for unlabelled samples."""
    names = rec.label_names or []
    return UNLABELLED if not 0 <= k < len(names) else behaviour_colours(names)[names[k]]


def _bands(ax, rec: Recording) -> None:
    """Shade each labelled run of samples in its behaviour's colour."""
    names = rec.label_names or []
    seen = set()
    for a, b, k in rec.segments_from_labels():
        name = names[k] if 0 <= k < len(names) else "unlabelled"
        ax.axvspan(
            rec.t[a],
            rec.t[min(b, rec.n_samples - 1)],
            color=_colour(rec, k),
            alpha=0.15,
            lw=0,
            label=None if name in seen else name,
        )
        seen.add(name)


def plot_recording(rec: Recording, out_dir: str | Path, joints: list[str] | None = None) -> list[Path]:
    """Write ``joints.png``, ``gyro.png`` (when the recording has a gyro) and ``base_path.png`` (when it has a
    base pose) under ``out_dir``; returns their paths.

    joints: the channels to draw (default: the legs' and arms' motion joints present, else all).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [_joints(rec, out / "joints.png", joints)]
    if rec.gyro is not None:
        paths.append(_gyro(rec, out / "gyro.png"))
    if rec.base_pos is not None:
        paths.append(_base_path(rec, out / "base_path.png"))
    return paths


def _joints(rec: Recording, path: Path, joints: list[str] | None) -> Path:
    """The joint angles along time, legs and arms apart, behaviours as bands."""
    names = list(rec.joint_names)
    if joints is None:
        joints = [
            n for n in names if "leg_joint" in n or ("arm_joint" in n and not n.endswith("_5"))
        ] or names
    groups = [("legs", [n for n in joints if "leg" in n]), ("arms", [n for n in joints if "arm" in n])]
    groups = [g for g in groups if g[1]] or [("channels", joints)]
    fig, axes = plt.subplots(len(groups), 1, figsize=(14, 3.2 * len(groups)), sharex=True, squeeze=False)
    unit = getattr(rec, "angle_unit", "rad") or "rad"
    for ax, (title, chans) in zip(axes[:, 0], groups, strict=True):
        _bands(ax, rec)
        for n in chans:
            ax.plot(rec.t, rec.q[:, names.index(n)], lw=0.6, label=n)
        ax.set_ylabel(f"{title} ({unit})")
        # joints and behaviours named beside the axes, not over the data
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=6, ncol=1 + len(chans) // 14,
                  frameon=False)
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title("joint angles by behaviour")
    fig.tight_layout()
    return save_figure(fig, path)


def _gyro(rec: Recording, path: Path) -> Path:
    """The trunk gyroscope along time, behaviours as bands."""
    fig, ax = plt.subplots(figsize=(14, 3.5))
    _bands(ax, rec)
    for i, axis in enumerate("xyz"):
        ax.plot(rec.t, rec.gyro[:, i], lw=0.6, label=f"gyro {axis}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rad/s")
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, frameon=False)  # beside the data
    ax.set_title("trunk gyroscope by behaviour")
    fig.tight_layout()
    return save_figure(fig, path)


def _base_path(rec: Recording, path: Path) -> Path:
    """The base's path seen from above, each behaviour in its colour."""
    fig, ax = plt.subplots(figsize=(7, 6))
    lab = rec.labels if rec.labels is not None else np.full(rec.n_samples, -1)
    lnames = rec.label_names or []
    for a, b, k in rec.segments_from_labels() or [(0, rec.n_samples, -1)]:
        p = rec.base_pos[a : min(b + 1, rec.n_samples)]
        name = lnames[k] if 0 <= k < len(lnames) else "base"
        ax.plot(p[:, 0], p[:, 1], color=_colour(rec, int(lab[a])), lw=1.5, label=name)
    ax.plot(*rec.base_pos[0, :2], "ko", ms=4, label="start")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left", bbox_to_anchor=(1.005, 1.0),
              frameon=False)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("base path seen from above")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)
