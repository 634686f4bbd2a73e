"""The figures: one colour per behaviour across every figure of a run, and the phase-curve figure's labels."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgba

import hoapexp.plots.latent
import hoapexp.plots.recording
import hoapexp.plots.regen
import hoapexp.plots.tables
import hoapexp.plots.timeline
from hoapexp.data.recording import Recording
from hoapexp.evaluate.metrics import evaluate_segmentation, matched_names
from hoapexp.plots.colours import FIXED, UNMATCHED, action_colours, behaviour_colours
from hoapexp.segment.base import Segment
from hoapexp.tasks.segment import _figures

PLOTS = (hoapexp.plots.latent, hoapexp.plots.recording, hoapexp.plots.regen, hoapexp.plots.tables,
         hoapexp.plots.timeline)


@pytest.fixture
def drawn(monkeypatch):
    """Figure file name -> the figure, for every figure a plot module would save during the test (kept open
    for the test, closed after it)."""
    import matplotlib.pyplot as plt

    figs: dict[str, object] = {}

    def grab(fig, path, dpi=110):
        fig.canvas.draw()
        figs[Path(path).name] = fig
        return Path(path)

    for mod in PLOTS:
        monkeypatch.setattr(mod, "save_figure", grab)
    yield figs
    for fig in figs.values():
        plt.close(fig)


def _legend_colours(fig) -> dict[str, tuple]:
    """Behaviour name -> RGBA of every legend entry of ``fig`` ("action 3 (walk)", "action 3 (mostly walk)"
    and "walk" all name walk)."""
    out: dict[str, tuple] = {}
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        for handle, text in zip(leg.legend_handles, leg.get_texts(), strict=True):
            label = text.get_text()
            m = re.search(r"\((?:matched to |mostly )?([^()]+)\)$", label)
            name = m.group(1) if m else label
            if hasattr(handle, "get_facecolor"):
                fc = np.asarray(handle.get_facecolor(), float).reshape(-1, 4)[0]
            else:
                fc = to_rgba(handle.get_color())
            colour = tuple(np.round(fc[:3], 4))  # the hue: a band may be the same colour, transparent
            assert out.get(name, colour) == colour, (name, label)
            out[name] = colour
    return out


class _Model:
    """A phase model that reconstructs every point as the origin (the distance chart needs one per action)."""

    def reconstruct(self, z):
        return np.zeros_like(np.asarray(z, float))


def test_one_colour_per_behaviour_across_every_figure_of_a_run(tmp_path, drawn):
    # a recording of its own: behaviours in an order unlike the session's, one name the session lacks
    names = ["kick", "walk", "jump", "turn_left"]
    lab = np.repeat([0, 1, 2, 3, 1], 100)
    T = len(lab)
    t = np.arange(T) / 100.0
    rng = np.random.default_rng(0)
    Z = rng.normal(size=(T, 3))
    rec = Recording(t=t, q=rng.normal(size=(T, 2)), joint_names=["a", "b"], dt=0.01, labels=lab,
                    label_names=names, gyro=rng.normal(size=(T, 3)), base_pos=np.c_[t, t, t],
                    base_quat=np.tile([1.0, 0, 0, 0], (T, 1)))
    # found: action ids unlike the label order; before merging: each half its own segment
    ids = [2, 0, 3, 1, 0]
    after = [Segment(100 * i, 100 * (i + 1), a) for i, a in enumerate(ids)]
    before = [Segment(50 * i, 50 * (i + 1), i) for i in range(10)]
    peer = [Segment(0, 250, 0), Segment(250, 500, 1)]
    ev = {"rate_hz": 100.0, "tolerance_s": 0.5, "Z": Z}
    metrics = {"after_merge": evaluate_segmentation(after, lab, names, models=[_Model()] * 4, **ev),
               "before_merge": evaluate_segmentation(before, lab, names, models=[_Model()] * 10, **ev),
               "baselines": {"peer": evaluate_segmentation(peer, lab, names, **ev)}}
    action_labels = matched_names(metrics["after_merge"])
    assert action_labels == {2: "kick", 0: "walk", 3: "jump", 1: "turn_left"}
    names_before = matched_names(metrics["before_merge"], by="majority")
    _figures(metrics, tmp_path, Z, rec, after, action_labels, ["cycle"] * 4, before, {"peer": peer},
             names_before)
    hoapexp.plots.recording.plot_recording(rec, tmp_path)
    expected = {n: tuple(np.round(c[:3], 4)) for n, c in behaviour_colours(names).items()}
    assert expected["walk"] == tuple(np.round(to_rgba(FIXED["walk"])[:3], 4))  # the session's, in any order
    assert len(set(expected.values())) == len(names)
    for fig in ("timeline.png", "latent_actions.png", "allocation.png", "before_merge_allocation.png",
                "distance.png", "joints.png", "gyro.png", "base_path.png"):
        got = _legend_colours(drawn[fig])
        shown = {n: c for n, c in got.items() if n in expected}
        assert set(shown) == set(names), (fig, sorted(got))
        assert shown == expected, fig
    # before merging every segment is mostly one behaviour: each drawn in its colour, none grey (the row
    # third from the top: true, found, before merging, the peer)
    assert set(names_before) == set(range(10))
    ax = drawn["timeline.png"].axes[0]
    row = [c for c in ax.collections if abs(c.get_paths()[0].vertices[:, 1].min() - 1.05) < 1e-9]
    assert len(row) == 10
    for seg, bar in zip(before, row, strict=True):
        assert tuple(np.round(bar.get_facecolor()[0][:3], 4)) == expected[names[lab[seg.start]]]


def test_actions_matched_to_no_behaviour_are_greys_apart():
    got = action_colours([0, 1, 2, 3], {1: "walk"}, ["walk", "kick"])
    assert got[1] == to_rgba(FIXED["walk"])
    greys = [got[a] for a in (0, 2, 3)]
    assert greys[0] == to_rgba(UNMATCHED) and len(set(greys)) == 3
    assert all(c[0] == c[1] == c[2] for c in greys)


def test_the_phase_curve_figure_says_what_each_panel_is(tmp_path, drawn):
    th = np.linspace(0, 4 * np.pi, 400)
    circle = lambda a: np.c_[np.cos(a), np.sin(a), 0.1 * np.sin(2 * a)]  # noqa: E731
    replay = SimpleNamespace(z_of_theta=circle, z_data=circle(th) + 0.01, phase_rate=5.24)
    run = SimpleNamespace(name="phase_iter3", extras={"walking": np.ones(400, bool), "z": circle(th),
                                                      "theta": th},
                          recording=SimpleNamespace(t=np.arange(400) * 0.01))
    hoapexp.plots.regen.plot_phase_curve(replay, run, tmp_path / "phase_curve_phase.png", title="phase")
    fig = drawn["phase_curve_phase.png"]
    ax3, ax2 = [a for a in fig.axes if a.get_label() != "<colorbar>"][:2]
    assert (ax3.get_xlabel(), ax3.get_ylabel(), ax3.get_zlabel()) == ("latent z1", "latent z2", "latent z3")
    assert ax2.get_xlabel() == "phase theta mod 2 pi (rad)" and "control steps" in ax2.get_ylabel()
    assert "latent curve" in ax3.get_title() and "time spent along the cycle" in ax2.get_title()
    assert "0.0315 rad a 10 ms step (the replay's 0.0524)" in ax2.get_title()
    bars = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert len(bars) == 1 and bars[0].get_ylabel() == "phase theta of the points sent (rad)"
    for ax in (ax3, ax2):
        assert ax.get_legend() is not None and len(ax.get_legend().get_texts()) >= 2
