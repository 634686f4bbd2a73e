"""The natural view of a segmentation: the found segments under the true behaviours, along time."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.plots.colours import UNMATCHED, behaviour_colours  # noqa: E402
from hoapexp.segment.base import Segment  # noqa: E402


def _runs(lab: np.ndarray) -> list[tuple[int, int, int]]:
    cut = np.flatnonzero(np.diff(lab) != 0) + 1
    return [(int(a), int(b), int(lab[a])) for a, b in zip(np.r_[0, cut], np.r_[cut, len(lab)], strict=True)]


def plot_timeline(segments: Sequence[Segment], path: str | Path, rate_hz: float,
                  labels: np.ndarray | None = None, label_names: Sequence[str] | None = None,
                  action_names: dict[int, str] | None = None, kinds: Sequence[str] | None = None,
                  windows: Sequence[tuple[int, int, int]] | None = None, title: str = "segmentation",
                  others: Sequence[tuple[str, Sequence[Segment], dict[int, str] | None]] = (),
                  note: str = "") -> Path:
    """A row of true behaviours (when labelled) over a row of found segments and, below, one row per entry
    of ``others`` ((row name, segments, action names): the segments before merging, a peer's), time in s.

    A found segment takes the colour of the behaviour its action was named (``action_names``: action id ->
    behaviour name; the colours of :mod:`hoapexp.plots.colours`); a segment of an action named none is grey
    with its id. True cuts are black lines, found cuts red ones; annotated transition windows are shaded.
    ``note`` is added to the title (what the rows' names mean).
    """
    names = list(label_names or [])
    colour = behaviour_colours([*names, *(action_names or {}).values(),
                                *[n for _, _, m in others for n in (m or {}).values()]])
    T = segments[-1].end if segments else (len(labels) if labels is not None else 0)
    found = [("found", list(segments), action_names or {}, kinds)]
    found += [(n, list(segs), names_ or {}, None) for n, segs, names_ in others]
    rows = len(found) + (labels is not None)
    fig, ax = plt.subplots(figsize=(12, 1.1 + 0.5 * rows))
    handles = [Patch(color=colour[n], label=n) for n in names]
    top = rows - 1  # rows from the top: true, found, others
    if labels is not None:
        _true_row(ax, np.asarray(labels), names, colour, windows, rate_hz, top, rows)
        top -= 1
    ticks, tick_names, unmatched = [], [], False
    for k, (row, segs, amap, knd) in enumerate(found):
        unmatched |= _found_row(ax, segs, amap, knd, colour, rate_hz, top - k, T)
        ticks.append(top - k + 0.5)
        tick_names.append(row)
    if labels is not None:
        ticks.append(rows - 0.5)
        tick_names.append("true")
    if unmatched:
        handles.append(Patch(color=UNMATCHED, label="matched to no behaviour"))
    ax.set_yticks(ticks, tick_names)
    ax.set_ylim(0, rows)
    ax.set_xlim(0, T / rate_hz)
    ax.set_xlabel("time (s)")
    if labels is not None:
        title += " (red: found cuts; black: true cuts" + ("; grey: annotated transition windows" if windows
                                                          else "") + ")" + (f"\n{note}" if note else "")
    ax.set_title(title, fontsize=9)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), frameon=False)
    fig.tight_layout()
    return save_figure(fig, path)


def _true_row(ax, labels: np.ndarray, names: list[str], colour: dict, windows, rate_hz: float, y: int,
              rows: int) -> None:
    """The true behaviours in row ``y``, the true cuts across every row, the transition windows shaded."""
    for a, b, lab in _runs(labels):
        if lab >= 0:
            ax.broken_barh([(a / rate_hz, (b - a) / rate_hz)], (y + 0.05, 0.9), color=colour[names[lab]])
    for c in np.flatnonzero(np.diff(labels) != 0) + 1:
        ax.plot([c / rate_hz] * 2, [0.0, rows], color="k", lw=1.2)
    for ws, _, we in windows or []:
        ax.axvspan(ws / rate_hz, we / rate_hz, color="0.5", alpha=0.25, lw=0)


def _found_row(ax, segs: list[Segment], amap: dict[int, str], knd, colour: dict, rate_hz: float, y: int,
               T: int) -> bool:
    """One row of segments, each in its action's behaviour colour and labelled with its action (and kind)
    where wide enough, its cuts red; whether a segment's action is matched to no behaviour."""
    unmatched = False
    for s in segs:
        name = amap.get(s.action)
        unmatched |= name is None
        ax.broken_barh([(s.start / rate_hz, (s.end - s.start) / rate_hz)], (y + 0.05, 0.9),
                       color=colour.get(name, UNMATCHED))
        kind = knd[s.action] if knd is not None and s.action < len(knd) else ""
        if (s.end - s.start) / max(T, 1) > 0.04:
            ax.text((s.start + s.end) / 2 / rate_hz, y + 0.5, f"{s.action}{' ' + kind if kind else ''}",
                    ha="center", va="center", fontsize=7)
    for s in segs[1:]:
        ax.plot([s.start / rate_hz] * 2, [y, y + 1.0], color="r", lw=1.2)
    return unmatched
