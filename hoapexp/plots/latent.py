"""Paper 1 Fig 5: the latent curves coloured by abstract action (and, beside them, by true behaviour)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.plots.colours import UNLABELLED, action_colours, behaviour_colours  # noqa: E402
from hoapexp.segment.base import Segment  # noqa: E402


def _scatter3d(ax, Z: np.ndarray, groups: list[tuple[np.ndarray, str, tuple]], title: str) -> None:
    """Each (mask, legend name, colour) of ``groups`` as one scatter of Z (T, 3)."""
    for m, label, colour in groups:
        if m.any():
            ax.scatter(Z[m, 0], Z[m, 1], Z[m, 2], s=2, color=colour, label=label)
    ax.set_xlabel("latent z1")
    ax.set_ylabel("latent z2")
    ax.set_zlabel("latent z3")
    ax.set_title(title)
    ax.legend(markerscale=5, fontsize=7, loc="upper left")


def plot_latent_actions(Z: np.ndarray, segments: list[Segment], path: str | Path,
                        labels: np.ndarray | None = None, label_names: list[str] | None = None,
                        action_names: dict[int, str] | None = None) -> Path:
    """Z (T, 3) coloured by each frame's action (named with ``action_names``, its matched behaviour, where
    given, and in that behaviour's colour: :mod:`hoapexp.plots.colours`); a second panel by the true labels
    when known."""
    action = np.full(len(Z), -1)
    for s in segments:
        action[s.start:s.end] = s.action
    n_panels = 2 if labels is not None else 1
    fig = plt.figure(figsize=(6 * n_panels, 5))
    ax = fig.add_subplot(1, n_panels, 1, projection="3d")
    names = action_names or {}
    behaviours = list(label_names or [])
    ids = sorted({s.action for s in segments})
    colour = action_colours(ids, names, behaviours)
    groups = [(action == a, f"action {a}" + (f" ({names[a]})" if names.get(a) else ""), colour[a])
              for a in ids]
    _scatter3d(ax, Z, groups, "abstract actions (each in its matched behaviour's colour)")
    if labels is not None:
        lab = np.asarray(labels)
        bc = behaviour_colours(behaviours)
        groups = [(lab == k, n, bc[n]) for k, n in enumerate(behaviours)]
        groups.append((lab < 0, "unlabelled", to_rgba(UNLABELLED)))
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        _scatter3d(ax2, Z, groups, "true behaviours")
    fig.tight_layout()
    return save_figure(fig, path)
