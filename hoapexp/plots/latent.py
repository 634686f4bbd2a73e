"""Paper 1 Fig 5: the latent curves coloured by abstract action (and, beside them, by true behaviour)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.segment.base import Segment  # noqa: E402


def _scatter3d(ax, Z: np.ndarray, colour_idx: np.ndarray, names: list[str], title: str) -> None:
    cmap = plt.get_cmap("tab10")
    for k in np.unique(colour_idx):
        m = colour_idx == k
        label = names[k] if 0 <= k < len(names) else f"{k}"
        ax.scatter(Z[m, 0], Z[m, 1], Z[m, 2], s=2, color=cmap(int(k) % 10), label=label)
    ax.set_xlabel("z1")
    ax.set_ylabel("z2")
    ax.set_zlabel("z3")
    ax.set_title(title)
    ax.legend(markerscale=5, fontsize=7, loc="upper left")


def plot_latent_actions(Z: np.ndarray, segments: list[Segment], path: str | Path,
                        labels: np.ndarray | None = None, label_names: list[str] | None = None,
                        action_names: dict[int, str] | None = None) -> Path:
    """Z (T, 3) coloured by each frame's action (named with ``action_names``, its matched behaviour, where
    given); a second panel by the true labels when known."""
    action = np.full(len(Z), -1)
    for s in segments:
        action[s.start:s.end] = s.action
    n_panels = 2 if labels is not None else 1
    fig = plt.figure(figsize=(6 * n_panels, 5))
    ax = fig.add_subplot(1, n_panels, 1, projection="3d")
    n_act = int(action.max()) + 1
    names = action_names or {}
    legend = [f"action {a}" + (f" ({names[a]})" if names.get(a) else "") for a in range(n_act)]
    _scatter3d(ax, Z, action, legend, "abstract actions")
    if labels is not None:
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        _scatter3d(ax2, Z, np.asarray(labels), list(label_names or []), "true behaviours")
    fig.tight_layout()
    return save_figure(fig, path)
