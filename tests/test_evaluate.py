"""Evaluation against labels: exact numbers on small synthetic cases."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hoapexp.errors import DataError
from hoapexp.evaluate.metrics import allocation_table, contingency, evaluate_segmentation, matching
from hoapexp.plots.tables import plot_segmentation_tables
from hoapexp.segment.base import Segment

RATE = 10.0  # 0.5 s tolerance = 5 frames
NAMES = ["walk", "turn", "kick"]


def _labels(runs):
    return np.concatenate([np.full(n, k) for k, n in runs]).astype(np.int64)


LAB = _labels([(0, 40), (1, 30), (0, 40), (2, 20)])  # true cuts 40, 70, 110; T = 130


def _segs(bounds, actions):
    return [Segment(a, b, c) for a, b, c in zip(bounds[:-1], bounds[1:], actions, strict=True)]


def test_perfect_segmentation():
    segs = _segs([0, 40, 70, 110, 130], [0, 1, 0, 2])
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE)
    assert (ev["precision"], ev["recall"], ev["f1"]) == (1.0, 1.0, 1.0)
    assert ev["frame_accuracy"] == 1.0 and ev["frame_accuracy_majority"] == 1.0
    assert ev["types_captured"] == 3 and ev["captured"] == NAMES and ev["n_types"] == 3
    assert ev["true_cuts"] == [40, 70, 110] and ev["n_segments"] == 4 and ev["n_actions"] == 3
    np.testing.assert_array_equal(ev["allocation"], np.eye(3))
    json.dumps(ev)  # plain types only


def test_each_segment_its_own_action_walk_split():
    # the two walks get different actions: Hungarian matches one of them, the other walk is unmatched
    segs = _segs([0, 40, 70, 110, 130], [0, 1, 2, 3])
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE)
    assert ev["precision"] == 1.0 and ev["recall"] == 1.0
    assert ev["frame_accuracy"] == pytest.approx(90 / 130)
    assert ev["frame_accuracy_majority"] == 1.0
    assert ev["majority"] == [0, 1, 0, 2]
    # walk's matched action holds 40 of its 80 frames, tied with the other: not captured
    assert ev["captured"] == ["turn", "kick"]
    np.testing.assert_allclose(ev["allocation"][0], [0.5, 0, 0.5, 0])


def test_shifted_cut_within_tolerance_counts():
    for shift, ok in [(5, True), (-5, True), (6, False)]:
        segs = _segs([0, 40 + shift, 70, 110, 130], [0, 1, 0, 2])
        ev = evaluate_segmentation(segs, LAB, NAMES, RATE, tolerance_s=0.5)
        assert ev["precision"] == (1.0 if ok else 2 / 3) and ev["recall"] == (1.0 if ok else 2 / 3), shift
        assert ev["margin_frames"] == 6


def test_missing_cut_lowers_recall_by_one_third():
    segs = _segs([0, 40, 110, 130], [0, 1, 2])  # the cut at 70 is missing
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE)
    assert ev["precision"] == 1.0 and ev["recall"] == pytest.approx(2 / 3)
    assert ev["f1"] == pytest.approx(0.8)
    # action 1 holds turn (30) and the second walk (40): its majority is walk, but one-to-one the best is
    # 0->walk (40), 1->turn (30), 2->kick (20)
    assert ev["majority"] == [0, 0, 2] and ev["hungarian"] == [0, 1, 2]
    assert ev["frame_accuracy"] == pytest.approx(90 / 130)
    assert ev["frame_accuracy_majority"] == pytest.approx(100 / 130)
    # walk: its matched action 0 ties with action 1 (40 frames each); turn: only 30 of action 1's 70 frames
    assert ev["captured"] == ["kick"]


def test_extra_cut_lowers_precision():
    segs = _segs([0, 20, 40, 70, 110, 130], [0, 0, 1, 0, 2])
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE)
    assert ev["precision"] == 0.75 and ev["recall"] == 1.0
    assert ev["frame_accuracy"] == 1.0  # the extra cut keeps the action


def test_no_cuts_and_unlabelled_frames():
    lab = LAB.copy()
    lab[:10] = -1
    ev = evaluate_segmentation([Segment(0, 130, 0)], lab, NAMES, RATE)
    assert ev["precision"] == 0.0 and ev["recall"] == 0.0
    assert ev["frame_accuracy"] == pytest.approx(70 / 120)  # unlabelled frames do not count
    one = evaluate_segmentation([Segment(0, 50, 0)], np.zeros(50, np.int64), ["walk"], RATE)
    assert one["precision"] == 1.0 and one["recall"] == 1.0 and one["types_captured"] == 1


def test_allocation_rows_sum_to_one():
    rng = np.random.default_rng(0)
    lab = rng.integers(0, 4, 500)
    cuts = np.sort(rng.choice(np.arange(1, 500), 12, replace=False))
    b = [0, *cuts.tolist(), 500]
    segs = _segs(b, rng.integers(0, 5, len(b) - 1))
    counts, ids = contingency(segs, lab, 4)
    alloc = allocation_table(counts)
    np.testing.assert_allclose(alloc.sum(axis=1), 1.0)
    assert alloc.shape == (4, len(ids)) and counts.sum() == 500
    m = matching(counts)
    assert m["frame_accuracy"] <= m["frame_accuracy_majority"] + 1e-12


class _Centre:
    """A phase model whose curve is one point: reconstruct(z) = c."""

    def __init__(self, c):
        self.c = np.asarray(c, float)

    def theta(self, z):
        return np.zeros(len(z))

    def z(self, theta):
        return np.tile(self.c, (len(theta), 1))

    def reconstruct(self, z):
        return np.tile(self.c, (len(z), 1))


def test_distance_table_and_label_models(tmp_path):
    Z = np.zeros((130, 3))
    Z[LAB == 1] = [3.0, 0, 0]
    Z[LAB == 2] = [0, 4.0, 0]
    segs = _segs([0, 40, 70, 110, 130], [0, 1, 0, 2])
    models = [_Centre([0, 0, 0]), _Centre([3, 0, 0]), _Centre([0, 4, 0])]
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE, Z=Z, models=models,
                               fit_model=lambda P: _Centre(P.mean(axis=0)))
    np.testing.assert_allclose(ev["distance"], [[0, 3, 4], [3, 0, 5], [4, 5, 0]])
    np.testing.assert_allclose(ev["label_model_distance"], [[0, 3, 4], [3, 0, 5], [4, 5, 0]])
    paths = plot_segmentation_tables(ev, tmp_path)
    assert [p.name for p in paths] == ["allocation.png", "allocation_heatmap.png", "distance.png",
                                       "distance_heatmap.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    json.dumps(ev)


def test_segments_must_tile_the_labels():
    with pytest.raises(DataError, match="do not tile"):
        evaluate_segmentation([Segment(0, 100, 0)], LAB, NAMES, RATE)
    with pytest.raises(DataError, match="labels outside"):
        evaluate_segmentation([Segment(0, 130, 0)], LAB + 5, NAMES, RATE)


def test_a_cut_inside_the_annotated_window_counts():
    # true cut 40 annotated as a transition from 30 to 52; a cut at 50 misses the 0.5 s tolerance (5 frames)
    segs = _segs([0, 50, 70, 110, 130], [0, 1, 0, 2])
    windows = [(30, 40, 52)]
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE, windows=windows)
    assert ev["precision"] == pytest.approx(2 / 3) and ev["recall"] == pytest.approx(2 / 3)
    assert ev["precision_window"] == 1.0 and ev["recall_window"] == 1.0 and ev["f1_window"] == 1.0
    # one to one: two cuts in one window count once
    segs = _segs([0, 35, 50, 70, 110, 130], [0, 1, 1, 0, 2])
    ev = evaluate_segmentation(segs, LAB, NAMES, RATE, windows=windows)
    assert ev["precision_window"] == pytest.approx(3 / 4) and ev["recall_window"] == 1.0
    # outside the window and the tolerance: no hit
    ev = evaluate_segmentation(_segs([0, 55, 70, 110, 130], [0, 1, 0, 2]), LAB, NAMES, RATE, windows=windows)
    assert ev["recall_window"] == pytest.approx(2 / 3)
    # without windows the window scores are the plain ones
    ev = evaluate_segmentation(_segs([0, 50, 70, 110, 130], [0, 1, 0, 2]), LAB, NAMES, RATE)
    assert (ev["precision_window"], ev["recall_window"]) == (ev["precision"], ev["recall"])


def test_ari_is_one_for_the_labels_and_near_zero_for_chance():
    assert evaluate_segmentation(_segs([0, 40, 70, 110, 130], [0, 1, 0, 2]), LAB, NAMES, RATE)["ari"] == 1.0
    # renaming the actions changes nothing
    assert evaluate_segmentation(_segs([0, 40, 70, 110, 130], [5, 3, 5, 9]), LAB, NAMES, RATE)["ari"] == 1.0
    ev = evaluate_segmentation(_segs([0, 130], [0]), LAB, NAMES, RATE)
    assert ev["ari"] == pytest.approx(0.0, abs=1e-12)


def test_behaviour_margins_from_segment_distances():
    from hoapexp.evaluate.metrics import behaviour_margins

    segs = _segs([0, 40, 70, 110, 130], [0, 1, 0, 2])  # walk, turn, walk, kick
    D = np.array([[0, 1.0, 0.2, 0.9], [1.0, 0, 0.8, 0.7], [0.2, 0.8, 0, 0.6], [0.9, 0.7, 0.6, 0]])
    m = behaviour_margins(D, segs, LAB)
    assert m["max_same"] == 0.2 and m["min_different"] == 0.6 and m["margin"] == pytest.approx(0.4)
    m = behaviour_margins(D[:2, :2], segs[:2], LAB)  # no behaviour twice: no same-behaviour distance
    assert m["max_same"] is None and m["min_different"] == 1.0 and m["margin"] is None


def test_the_timeline_has_a_row_for_each_segmentation(tmp_path):
    from hoapexp.evaluate.metrics import matched_names
    from hoapexp.plots.timeline import plot_timeline

    after = _segs([0, 40, 70, 110, 130], [0, 1, 0, 2])
    before = _segs([0, 20, 40, 70, 110, 130], [0, 1, 2, 3, 4])
    ev = evaluate_segmentation(before, LAB, NAMES, RATE)
    names = matched_names(ev)
    assert set(names.values()) <= set(NAMES) and len(names) == 3  # three behaviours, five actions
    path = plot_timeline(after, tmp_path / "t.png", RATE, labels=LAB, label_names=NAMES,
                         action_names={0: "walk", 1: "turn", 2: "kick"},
                         others=[("before merging", before, names)])
    assert path.stat().st_size > 5_000
