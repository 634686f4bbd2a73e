"""What the baseline segmenters share: their input rule, seconds to frames, the energy rule, cuts to
segments."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.params import Number
from hoapexp.segment.base import Segment, Segmenter

#: a duration in seconds
SECONDS = Number(0.0, low_open=True, note="seconds")
#: a sample rate
RATE = Number(0.0, low_open=True, note="samples per second")
#: a fraction of variance kept
ENERGY = Number(0.0, 1.0, low_open=True, note="a fraction of the variance")


class BaselineSegmenter(Segmenter):
    """A segmenter whose windows are set in seconds: a recording shorter than them is refused."""

    too_short_hint: ClassVar[str] = "use a longer recording or shorter windows, in seconds"


def frames(seconds: float, rate_hz: float, key: str, minimum: int = 1) -> int:
    """``seconds`` as a whole number of frames (at least ``minimum``)."""
    if not (np.isfinite(seconds) and seconds > 0):
        raise ConfigError(key, seconds, "a positive duration in seconds")
    return max(minimum, int(round(seconds * rate_hz)))


def energy_rank(explained_variance_ratio: np.ndarray, energy: float, max_rank: int | None = None) -> int:
    """The smallest r whose first r components keep at least ``energy`` of the variance (Barbic's tau)."""
    cum = np.cumsum(np.asarray(explained_variance_ratio, float))
    r = int(np.searchsorted(cum, energy - 1e-12) + 1)
    r = min(r, len(cum))
    return max(1, min(r, max_rank) if max_rank is not None else r)


def segments_from_cuts(cuts: list[int], T: int, actions: list[int] | None = None) -> list[Segment]:
    """Segments tiling [0, T) from sorted cut frames; each its own action unless ``actions`` is given."""
    bounds = [0, *sorted({int(c) for c in cuts if 0 < c < T}), T]
    out = []
    for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        out.append(Segment(a, b, i if actions is None else int(actions[i])))
    return out
