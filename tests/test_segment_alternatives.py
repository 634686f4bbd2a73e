"""The curve segmenter's alternatives: local time scales, the mixture threshold, placement by the passage."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from ruptures.metrics import precision_recall

from hoapexp.errors import ConfigError
from hoapexp.segment.base import bkps, check_segments
from hoapexp.segment.curves import CurveSegmenter
from hoapexp.segment.scales import PeriodProfile, ladder, local_periods, union_cuts
from hoapexp.segment.synthetic import closed_curves
from hoapexp.segment.threshold import mixture_split
from hoapexp.segment.transition import read_passage

torch.set_num_threads(1)


def test_mixture_split_lies_between_two_groups_and_is_none_for_one():
    rng = np.random.default_rng(0)
    d = np.r_[rng.normal(0.1, 0.05, 60), rng.normal(1.5, 0.2, 40)]
    m = mixture_split(d)
    assert m["two_groups"] and 0.3 < m["split"] < 1.1
    assert m["means"][0] == pytest.approx(0.1, abs=0.05) and m["means"][1] == pytest.approx(1.5, abs=0.1)
    assert m["gap_below"] > 0 and m["gap_above"] > 0 and m["n_pairs"] == 100
    one = mixture_split(rng.normal(0.5, 0.1, 100))
    assert one["split"] is None and not one["two_groups"] and one["bic_one"] < one["bic_two"]
    assert mixture_split(np.r_[0.1, 0.2, np.nan])["split"] is None  # too few distances


def test_read_passage_finds_a_pause_between_two_behaviours_and_cuts_at_its_middle():
    rng = np.random.default_rng(1)
    n1, n2, n3 = 40, 30, 40
    pause = np.tile([5.0, 5.0, 5.0], (n2, 1)) + rng.normal(0, 0.01, (n2, 3))
    X = np.concatenate([rng.normal(0, 1, (n1, 3)), pause, rng.normal(0, 1, (n3, 3))])
    # each behaviour's model: small errors on its own points, large on the others'
    e_a = np.r_[np.full(n1, 0.01), np.full(n2 + n3, 50.0)]
    e_b = np.r_[np.full(n1 + n2, 50.0), np.full(n3, 0.01)]
    r = read_passage(X, e_a, e_b, sigma2=0.01)
    assert r["pause"] and abs(r["c1"] - n1) <= 1 and abs(r["c2"] - (n1 + n2)) <= 1
    assert abs(r["cut"] - (n1 + n2 // 2)) <= 1
    # no pause: the cut is where the errors cross
    e_a2, e_b2 = np.r_[np.full(50, 0.01), np.full(50, 9.0)], np.r_[np.full(50, 9.0), np.full(50, 0.01)]
    r2 = read_passage(rng.normal(0, 1, (100, 3)), e_a2, e_b2, sigma2=0.01)
    assert not r2["pause"] and r2["cut"] == 50


def test_a_pause_that_sways_once_is_read_as_a_pause():
    # a weight shift between two behaviours: the posture leaves and comes back (a parabola over time), which
    # no straight line through the pause follows
    rng = np.random.default_rng(2)
    n1, n2, n3 = 40, 30, 40
    u = np.linspace(-1, 1, n2)[:, None]
    sway = np.array([5.0, 5.0, 5.0]) + 2.0 * (1 - u**2) * np.array([1.0, -0.5, 0.0])
    X = np.concatenate([rng.normal(0, 1, (n1, 3)), sway + rng.normal(0, 0.01, (n2, 3)),
                        rng.normal(0, 1, (n3, 3))])
    e_a = np.r_[np.full(n1, 0.01), np.full(n2 + n3, 50.0)]
    e_b = np.r_[np.full(n1 + n2, 50.0), np.full(n3, 0.01)]
    r = read_passage(X, e_a, e_b, sigma2=0.01)
    assert r["pause"] and abs(r["c1"] - n1) <= 1 and abs(r["c2"] - (n1 + n2)) <= 1
    # the sway is explained to its noise; a straight line through it (order 1) is not
    assert r["mse"] < 0.005
    assert read_passage(X, e_a, e_b, sigma2=0.01, order=1)["mse"] > 10 * r["mse"]


def test_segments_are_compared_without_the_transitions_shared_into_them():
    from hoapexp.segment.curves import _Part

    Zw = np.arange(100, dtype=float)[:, None] * np.ones((1, 3))
    part = _Part(10, 60, None, 0.0)
    core = CurveSegmenter._core(Zw, part, [(5, 15), (50, 70)])
    assert core[:, 0].tolist() == list(range(15, 50))
    # a part that is nearly all transition keeps its points
    assert len(CurveSegmenter._core(Zw, _Part(10, 20, None, 0.0), [(10, 18)])) == 10


def test_local_periods_follow_a_change_of_cycle_and_scales_unite_their_cuts():
    t = np.arange(1200, dtype=float)
    ph = np.where(t < 600, 2 * np.pi * t / 20, 2 * np.pi * 600 / 20 + 2 * np.pi * (t - 600) / 60)
    Z = np.c_[np.cos(ph), np.sin(ph), 0.1 * np.cos(2 * ph)]
    w = local_periods(Z, window=200, min_lag=5, max_lag=150)
    first = [p for a, b, p in w if b <= 600]
    last = [p for a, b, p in w if a >= 600]
    assert first and last and all(abs(p - 20) < 2 for p in first) and all(abs(p - 60) < 4 for p in last)
    prof = PeriodProfile(w, 40.0)
    assert abs(prof.at(0, 500) - 20) < 2 and abs(prof.at(700, 1200) - 60) < 4
    assert prof.scales() == sorted(prof.scales(), reverse=True) and len(prof.scales()) >= 2
    assert ladder(20.0) == pytest.approx(2 ** (round(2 * np.log2(20)) / 2))
    assert union_cuts([(60.0, [300, 900]), (20.0, [305, 600])]) == [300, 600, 900]
    half = prof.scaled(2)
    assert half.default == 20.0 and half.windows[0][2] == pytest.approx(w[0][2] / 2)


@pytest.mark.parametrize("alt", [{"time_scales": "local"}, {"same_behaviour": "mixture"},
                                 {"placement": "passage"}])
def test_each_alternative_segments_the_synthetic_run(alt):
    Z, labels, names = closed_curves(seed=1)
    seg = CurveSegmenter(rate_hz=30.0, merge_ratio=2.0, progress=False, **alt).fit(Z)
    check_segments(seg.segments_, len(Z))
    true = [int(c) for c in np.flatnonzero(np.diff(labels)) + 1] + [len(labels)]
    p, r = precision_recall(true, bkps(seg.segments_), margin=30)
    assert p >= 0.8 and r >= 0.8, alt
    est = seg.estimates_
    assert est["same_behaviour_from"] in ("ratio", "mixture") and est["time_scales_s"]
    if alt.get("same_behaviour") == "mixture":
        assert est["mixture"] is not None and est["mixture"]["n_pairs"] >= 1
        if est["same_behaviour_from"] == "mixture":
            assert est["same_behaviour_D"] == pytest.approx(est["mixture"]["split"])


def test_an_unknown_alternative_names_its_parameter():
    with pytest.raises(ConfigError, match="time_scales"):
        CurveSegmenter(time_scales="both").fit(np.zeros((100, 3)))
