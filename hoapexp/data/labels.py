"""Labels beside a recording: ``start,end,label`` CSV files and ``label`` columns, read and written.

Frames are 0-based and ``end`` is exclusive; label names are numbered in order of first appearance; frames
that no row covers are -1 (unlabelled).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from hoapexp.errors import DataError
from hoapexp.io import write_csv


def parse_label_column(src: str, cells: list[str]) -> tuple[np.ndarray, list[str]]:
    """A ``label`` column: integers (-1 or empty: unlabelled) or names (numbered in order of appearance)."""
    filled = [c for c in cells if c]
    try:
        ints = [int(c) for c in filled]
        lab = np.array([int(c) if c else -1 for c in cells], np.int64)
        if min(ints, default=0) < -1:
            raise DataError(src, f"label {min(ints)} is negative (only -1 marks unlabelled samples)")
        n = max(ints, default=-1) + 1
        return lab, [str(i) for i in range(n)]
    except ValueError:
        pass
    names: list[str] = []
    for c in filled:
        if c not in names:
            names.append(c)
    lab = np.array([names.index(c) if c else -1 for c in cells], np.int64)
    return lab, names


def _read_rows(path: str, what: str) -> tuple[str, list[list[str]], list[str]]:
    """(file as found, its non-blank rows, its header lower-cased) of a ``what`` CSV (labels, windows)."""
    p = Path(str(path)).expanduser().absolute()
    src = str(p)
    if not p.is_file():
        raise DataError(src, f"{what} file not found")
    with open(p, newline="", errors="replace") as f:
        rows = [r for r in csv.reader(f) if any(c.strip() for c in r)]
    if not rows:
        raise DataError(src, f"the {what} file is empty")
    return src, rows, [h.strip().lower() for h in rows[0]]


def read_labels_csv(path: str, n_samples: int) -> tuple[np.ndarray, list[str]]:
    """A ``start,end,label`` CSV -> (T,) int labels (-1 unlabelled) and names in order of first appearance."""
    src, rows, header = _read_rows(path, "labels")
    if header[:3] != ["start", "end", "label"]:
        raise DataError(src, f"header is {','.join(rows[0])}", "expected 'start,end,label'")
    lab = np.full(n_samples, -1, np.int64)
    names: list[str] = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) < 3:
            raise DataError(src, f"line {i} has {len(r)} fields, expected start,end,label")
        try:
            a, b = int(r[0]), int(r[1])
        except ValueError:
            raise DataError(src, f"line {i}: start and end must be integer frames, got {r[0]!r}, {r[1]!r}"
                            ) from None
        name = r[2].strip()
        if a < 0 or b <= a:
            raise DataError(src, f"line {i}: segment [{a}, {b}) is empty or negative")
        if b > n_samples:
            raise DataError(src, f"line {i}: labels outside the recording: segment [{a}, {b}) ends after its "
                            f"{n_samples} samples", "frames are 0-based and end is exclusive")
        if np.any(lab[a:b] >= 0):
            raise DataError(src, f"line {i}: segment [{a}, {b}) overlaps an earlier row")
        if name not in names:
            names.append(name)
        lab[a:b] = names.index(name)
    if not names:
        raise DataError(src, "no label rows after the header")
    return lab, names


def read_windows_csv(path: str, trial: str, n_samples: int) -> list[tuple[int, int, int]]:
    """The annotated transition windows of one trial: (window_start, cut, window_end) frames per labelled cut.

    The CSV has the columns ``window_start, cut, window_end`` (and optionally ``trial``, ``segment``,
    ``label``); with a ``trial`` column only the rows of ``trial`` count. A row whose cut is the recording's
    last frame or beyond marks its end, not a cut, and is left out.
    """
    src, rows, header = _read_rows(path, "windows")
    need = ["window_start", "cut", "window_end"]
    if not set(need) <= set(header):
        raise DataError(src, f"header is {','.join(rows[0])}",
                        "expected columns window_start, cut, window_end")
    col = {k: header.index(k) for k in need}
    out = []
    for i, r in enumerate(rows[1:], start=2):
        if "trial" in header and r[header.index("trial")].strip() != trial:
            continue
        try:
            a, c, b = (int(r[col[k]]) for k in need)
        except (ValueError, IndexError):
            raise DataError(src, f"line {i}: window_start, cut and window_end must be integer frames"
                            ) from None
        if 0 < c < n_samples - 1:
            out.append((min(a, c), c, max(b, c)))
    return sorted(out, key=lambda w: w[1])


def write_labels_csv(labels: np.ndarray, label_names: list[str], path: str) -> Path:
    """Write (T,) labels as ``start,end,label`` rows (runs of -1 are left out), atomically."""
    lab = np.asarray(labels)
    cut = np.flatnonzero(np.diff(lab) != 0) + 1
    rows = [(int(a), int(b), label_names[int(lab[a])])
            for a, b in zip(np.r_[0, cut], np.r_[cut, len(lab)], strict=True) if lab[a] >= 0]
    return write_csv(path, ["start", "end", "label"], rows)
