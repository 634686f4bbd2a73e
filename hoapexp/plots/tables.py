"""Paper 1 Figs 6-9 as charts: the distance table (automatic networks vs hand-labelled patterns) and the
point-allocation table (each labelled pattern's frames over the automatic actions), as bars and heatmaps.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.plots.colours import action_colours, behaviour_colours  # noqa: E402


def bar_table(table: np.ndarray, row_names: Sequence[str], col_names: Sequence[str], path: str | Path,
              title: str, ylabel: str, ylim: tuple[float, float] | None = None,
              colours: Sequence | None = None) -> Path:
    """Grouped bars: one group per row, one bar per column (the papers' style). table: (R, C); ``ylim`` fixes
    the scale (fractions: (0, 1), the same in every run); ``colours``: one per column (default: tab10)."""
    table = np.asarray(table, dtype=float)
    R, C = table.shape
    fig, ax = plt.subplots(figsize=(min(12.0, max(5.0, 0.3 * R * max(1, C) + 2)), 3.8))
    width = 0.8 / max(C, 1)
    cmap, n_col = (plt.get_cmap("tab10"), 10) if C <= 10 else (plt.get_cmap("tab20"), 20)
    for c in range(C):
        ax.bar(np.arange(R) + (c - (C - 1) / 2) * width, np.nan_to_num(table[:, c]), width,
               label=str(col_names[c]), color=colours[c] if colours is not None else cmap(c % n_col))
    ax.set_xticks(np.arange(R), [str(n) for n in row_names], rotation=20)
    ax.set_ylabel(ylabel)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), frameon=False)  # beside the bars
    fig.tight_layout()
    return save_figure(fig, path)


def heatmap_table(table: np.ndarray, row_names: Sequence[str], col_names: Sequence[str], path: str | Path,
                  title: str, fmt: str = "{:.2f}", cmap: str = "viridis", cbar_label: str = "",
                  vrange: tuple[float, float] | None = None) -> Path:
    """A labelled heatmap of (R, C) ``table`` with the values written in the cells (NaN cells blank);
    ``vrange`` fixes the colour scale (fractions: (0, 1), the same in every run)."""
    table = np.asarray(table, dtype=float)
    R, C = table.shape
    fig, ax = plt.subplots(figsize=(max(4.0, 0.7 * C + 2.5), max(3.0, 0.45 * R + 1.5)))
    lo, hi = vrange if vrange is not None else (None, None)
    im = ax.imshow(np.ma.masked_invalid(table), cmap=cmap, aspect="auto", vmin=lo, vmax=hi)
    ax.set_xticks(np.arange(C), [str(n) for n in col_names], rotation=30, ha="right")
    ax.set_yticks(np.arange(R), [str(n) for n in row_names])
    for i in range(R):
        for j in range(C):
            if np.isfinite(table[i, j]):
                r, g, b, _ = im.cmap(im.norm(table[i, j]))
                dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5  # text readable on the cell's colour
                ax.text(j, i, fmt.format(table[i, j]), ha="center", va="center", fontsize=7,
                        color="white" if dark else "black")
    fig.colorbar(im, ax=ax, label=cbar_label)
    ax.set_title(title)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_segmentation_tables(metrics: dict, out: str | Path, prefix: str = "", names_by: str = "hungarian"
                             ) -> list[Path]:
    """The allocation (Figs 8-9) and, when present, distance (Figs 6-7) charts of an evaluation dict.

    ``metrics`` is what :func:`hoapexp.evaluate.metrics.evaluate_segmentation` returns. Each action is named
    with, and drawn in the colour of (:mod:`hoapexp.plots.colours`), the behaviour ``names_by`` gives it:
    ``hungarian`` (the one-to-one match of the frame accuracy) or ``majority`` (the label most of its frames
    carry: before merging, where several segments of one behaviour are actions of their own). Writes
    ``<prefix>allocation.png``, ``<prefix>allocation_heatmap.png`` and, with a distance table,
    ``<prefix>distance.png`` and ``<prefix>distance_heatmap.png`` into ``out``.
    """
    out = Path(out)
    labels = metrics["label_names"]
    matched = metrics.get(names_by) or [-1] * len(metrics["action_ids"])
    named = {int(a): labels[h] for a, h in zip(metrics["action_ids"], matched, strict=True)
             if h is not None and h >= 0}
    how = "mostly" if names_by == "majority" else "matched to"
    actions = [f"action {a}" + (f" ({how} {named[a]})" if a in named else "") for a in metrics["action_ids"]]
    a_colours = action_colours(metrics["action_ids"], named, labels)
    b_colours = behaviour_colours(labels)
    when = " (before merging)" if prefix.startswith("before") else " (after merging)" if prefix == "" else ""
    paths = []
    alloc = np.asarray(metrics["allocation"], float)
    paths.append(bar_table(alloc, labels, actions, out / f"{prefix}allocation.png",
                           "Allocation of each pattern's points to the automatic actions" + when,
                           "fraction of the pattern's points", ylim=(0.0, 1.0),
                           colours=[a_colours[int(a)] for a in metrics["action_ids"]]))
    paths.append(heatmap_table(alloc, labels, actions, out / f"{prefix}allocation_heatmap.png",
                               "Point allocation (rows: labelled patterns)" + when,
                               cbar_label="fraction of the pattern's points", vrange=(0.0, 1.0)))
    if metrics.get("distance") is not None:
        dist = np.array([[np.nan if v is None else v for v in row] for row in metrics["distance"]], float)
        paths.append(bar_table(dist, actions, labels, out / f"{prefix}distance.png",
                               "Average distance of each automatic network to each labelled pattern" + when,
                               "mean ||z - reconstruction|| (latent units)",
                               colours=[b_colours[n] for n in labels]))
        paths.append(heatmap_table(dist, actions, labels, out / f"{prefix}distance_heatmap.png",
                                   "Distance (rows: automatic actions)" + when, cmap="viridis_r",
                                   cbar_label="mean ||z - reconstruction|| (latent units)"))
    return paths
