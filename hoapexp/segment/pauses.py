"""Pauses between behaviours: Table 1 segments in which the robot stands still, split between neighbours.

A pause is no motion pattern: its net fits a near-standstill, and a person labelling a session puts the
switch inside it (where the next behaviour sets off). A segment is a pause when it lies between two others,
is at most ``max_cycles`` cycles long and holds a still run (smoothed speed below ``speed`` times the median
speed) of at least a sixth of a cycle; it is split at the end of its longest still run. The first or last
segment is a pause when at least ``end_frac`` of it is still; it joins its only neighbour. Two pauses never
touch: of neighbouring candidates the stiller one is the pause and the other stays motion (a kick holds
still for a moment too, but less long than the robot stands between behaviours). Each remaining net keeps
its own data; only the spans it labels grow.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter


def longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(start, end) of the longest run of True in mask ((0, 0) if none)."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    if len(edges) == 0:
        return 0, 0
    lengths = edges[1::2] - edges[::2]
    k = int(np.argmax(lengths))
    return int(edges[2 * k]), int(edges[2 * k + 1])


def still_mask(Z: np.ndarray, speed: float) -> np.ndarray:
    """(T,) True where the latent barely moves: smoothed |dZ| below ``speed`` times its median."""
    v = np.linalg.norm(np.diff(Z, axis=0), axis=1)
    v = median_filter(np.r_[v, v[-1:]], size=5)  # one noisy sample does not break a still run
    return v < speed * float(np.median(v))


def absorb_pauses(Z: np.ndarray, raw: list, period: float, speed: float = 0.1, max_cycles: float = 3.0,
                  end_frac: float = 0.4) -> tuple[list, list[tuple[int, int]], list[tuple[int, int]]]:
    """raw: Table 1's (start, end, ...) tuples in time order, tiling [0, T) of Z (T, 3).

    Returns (the tuples that are motion, the (start, end) span each now labels, the pauses' spans).
    """
    T = len(Z)
    kind, score = _candidates(Z, raw, period, speed, max_cycles, end_frac)
    _keep_the_stiller(kind, score)
    motion = [i for i, k in enumerate(kind) if k is None]
    pauses = [(int(raw[i][0]), int(raw[i][1])) for i, k in enumerate(kind) if k is not None]
    if not motion:
        return list(raw), [(s, e) for s, e, *_ in raw], []
    # the label boundary between consecutive motion segments: the split of the last pause between them
    starts = [0]
    for a, b in zip(motion[:-1], motion[1:], strict=True):
        cut = raw[b][0]
        for i in range(a + 1, b):
            cut = kind[i] if kind[i] != "end" else cut
        starts.append(int(cut))
    bounds = starts + [T]
    return [raw[i] for i in motion], list(zip(bounds[:-1], bounds[1:], strict=True)), pauses


def _candidates(Z: np.ndarray, raw: list, period: float, speed: float, max_cycles: float, end_frac: float
                ) -> tuple[list[int | str | None], np.ndarray]:
    """Per segment: None (motion), "end" (a still first or last segment) or the frame where an inner pause
    splits; and the length of its longest still run."""
    still = still_mask(Z, speed)
    min_run = max(5, int(round(period / 6)))
    kind: list[int | str | None] = [None] * len(raw)
    score = np.zeros(len(raw))
    for i, (s, e, *_) in enumerate(raw):
        if len(raw) < 2:
            break
        run = longest_run(still[s:e])
        score[i] = run[1] - run[0]
        if i == 0 or i == len(raw) - 1:
            kind[i] = "end" if still[s:e].mean() >= end_frac else None
        elif score[i] >= min_run and e - s <= max_cycles * period:
            kind[i] = s + run[1]
    return kind, score


def _keep_the_stiller(kind: list[int | str | None], score: np.ndarray) -> None:
    """Of two neighbouring pause candidates the stiller one stays a pause (the earlier on a tie); the other
    becomes motion again."""
    for i in sorted(range(len(kind)), key=lambda i: -score[i]):
        if kind[i] is None:
            continue
        for j in (i - 1, i + 1):
            if 0 <= j < len(kind) and kind[j] is not None and (score[j] > score[i] or
                                                               (score[j] == score[i] and j < i)):
                kind[i] = None
                break
