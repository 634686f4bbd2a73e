"""The contract every segmenter keeps, the one format of its segments, and the phase-model protocol.

A segmenter (a subclass of :class:`Segmenter`) follows scikit-learn's contract: ``__init__`` stores its
hyper-parameters only (each declared in ``params``, :mod:`hoapexp.params`), ``fit(Z)`` checks them and the
input once (:meth:`Segmenter.check_input`) and returns ``self``, and what it learned ends in ``_``:

- ``segments_``: list of :class:`Segment` in time order, tiling ``[0, T)`` without gaps or overlaps;
- ``actions_``: list indexed by action id: the action's model (a :class:`PhaseModel` with a ``kind``) or
  None where the segmenter has no model;
- ``segments_before_merge_``: the segments before redundant ones merge, each its own action id (a segmenter
  without a merging step: ``segments_``);
- ``nets_before_merge_``: the model of each segment before merging (``[]`` without models);
- ``kinds_``: each action's kind (cycle, stroke, still): its model's ``kind`` (``[]`` without models);
- ``estimates_``: the scales the segmenter took from the recording (None without);
- :meth:`Segmenter.segment_distances`: the same-behaviour distance between the final segments (None
  without).

Each optional output has its default here; a segmenter that has the output sets it in ``fit``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from hoapexp.errors import DataError
from hoapexp.params import Component


class _Default:
    """An optional output: what ``fit`` set on the instance, else the default ``fn(self)`` (computed on each
    access, from the outputs every segmenter has)."""

    def __init__(self, fn):
        self.fn, self.__doc__ = fn, fn.__doc__

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        return self if obj is None else self.fn(obj)


@dataclass(frozen=True)
class Segment:
    """Frames ``[start, end)`` (end exclusive) belonging to abstract action ``action``."""

    start: int
    end: int
    action: int

    def __len__(self) -> int:
        return self.end - self.start


@runtime_checkable
class PhaseModel(Protocol):
    """An abstract action: a closed curve in latent space parametrised by one phase ``theta``."""

    def theta(self, z: np.ndarray) -> np.ndarray:
        """(N, d) latent points -> (N,) phase in (-pi, pi]."""

    def z(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phase -> (N, d) latent points on the action's curve."""

    def reconstruct(self, z: np.ndarray) -> np.ndarray:
        """(N, d) -> (N, d): the curve point the model makes of each latent point."""


def cuts(segments: list[Segment]) -> list[int]:
    """Boundaries between consecutive segments (frames), without 0 and T."""
    return [s.end for s in segments[:-1]]


def bkps(segments: list[Segment]) -> list[int]:
    """ruptures' breakpoint format: the cuts followed by T."""
    return [s.end for s in segments]


def from_bkps(bkps_list: list[int], actions: list[int] | None = None) -> list[Segment]:
    """Segments from ruptures' breakpoints ``[c1, ..., T]``; each segment its own action unless given."""
    out, start = [], 0
    for i, end in enumerate(bkps_list):
        a = i if actions is None else int(actions[i])
        out.append(Segment(int(start), int(end), a))
        start = end
    return out


def merge_adjacent(segments: list[Segment]) -> list[Segment]:
    """Join consecutive segments that carry the same action id."""
    out: list[Segment] = []
    for s in segments:
        if out and out[-1].action == s.action and out[-1].end == s.start:
            out[-1] = Segment(out[-1].start, s.end, s.action)
        else:
            out.append(s)
    return out


def check_segments(segments: list[Segment], n_samples: int) -> None:
    """Raise AssertionError unless the segments tile [0, n_samples) in order."""
    assert segments, "no segments"
    assert segments[0].start == 0, segments[0]
    assert segments[-1].end == n_samples, (segments[-1], n_samples)
    for a, b in zip(segments[:-1], segments[1:], strict=True):
        assert a.end == b.start and a.start < a.end, (a, b)


class Segmenter(Component):
    """The base of every segmenter (the module doc): ``fit`` checks the parameters and the input, then
    :meth:`_fit_checked` segments; the optional outputs have their defaults here."""

    #: the latent dimensions the segmenter takes (None: any number)
    n_dims: ClassVar[int | None] = None
    #: what to do about a recording too short for it
    too_short_hint: ClassVar[str] = "give a longer recording, a few cycles of each behaviour"
    #: what its segments before merging are, said beside their scores
    before_merge_note: ClassVar[str] = ""

    def fit(self, Z: np.ndarray) -> Segmenter:
        """Segment Z (T, d): the outputs of the module doc; returns self."""
        self.check_params()
        self._fit_checked(self.check_input(Z))
        return self

    def _fit_checked(self, Z: np.ndarray) -> None:
        """Segment Z (T, d), already checked: set ``segments_``, ``actions_`` and any optional output."""
        raise NotImplementedError

    def min_samples(self) -> int:
        """The fewest samples the segmenter can work on with its parameters."""
        return 2

    # ------------------------------------------------------------------ the input check
    def _source(self) -> str:
        return f"{type(self).__name__} input"

    def check_input(self, Z: np.ndarray) -> np.ndarray:
        """Z as a (T, d) float array; raise :class:`DataError` when it has another shape, a NaN or an infinite
        value, or fewer than :meth:`min_samples` samples."""
        Z = np.asarray(Z, dtype=np.float64)
        d = self.n_dims
        if Z.ndim != 2 or Z.shape[1] < 1 or (d is not None and Z.shape[1] != d):
            raise DataError(self._source(), f"expected latent points of shape (T, {d or 'd'}), got {Z.shape}",
                            f"reduce the data to {d}-D first" if d else "")
        bad = ~np.isfinite(Z)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise DataError(self._source(), f"{int(bad.sum())} NaN or infinite values (first at sample {r}, "
                            f"dim {c})", "clean the data first")
        self.require_samples(len(Z), self.min_samples())
        return Z

    def require_samples(self, n: int, need: int, why: str = "") -> None:
        """Raise :class:`DataError` when ``n`` samples are fewer than ``need`` (``why``: what sets it)."""
        if n >= need:
            return
        rate = getattr(self, "rate_hz", None)
        secs = (lambda k: f" ({k / rate:.2f} s)") if isinstance(rate, int | float) and rate > 0 else \
            (lambda k: "")
        raise DataError(self._source(), f"too short to segment: {n} samples{secs(n)}, at least {need}"
                        f"{secs(need)} are needed{f' ({why})' if why else ''}", self.too_short_hint)

    # ------------------------------------------------------------------ the optional outputs' defaults
    @_Default
    def segments_before_merge_(self) -> list[Segment]:
        """The segments before merging: without a merging step, the segments themselves."""
        return list(self.segments_)

    @_Default
    def nets_before_merge_(self) -> list:
        """The model of each segment before merging: none."""
        return []

    @_Default
    def kinds_(self) -> list[str]:
        """Each action's kind: its model's ``kind`` where every action has a model, else none."""
        actions = list(self.actions_)
        if actions and all(getattr(a, "kind", None) for a in actions):
            return [a.kind for a in actions]
        return []

    @_Default
    def estimates_(self) -> dict | None:
        """The scales taken from the recording: none."""
        return None

    def segment_distances(self) -> np.ndarray | None:
        """(S, S) same-behaviour distance between the final segments: None without one."""
        return None
