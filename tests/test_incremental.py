"""Incremental CNLPCA segmentation (Table 1) and redundancy minimisation (Table 2) on synthetic curves."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from ruptures.metrics import precision_recall

from hoapexp.errors import ConfigError, DataError
from hoapexp.segment.base import PhaseModel, bkps, check_segments
from hoapexp.segment.incremental import CNLPCASegmenter
from hoapexp.segment.period import estimate_period
from hoapexp.segment.synthetic import closed_curves

torch.set_num_threads(1)
MARGIN = 30  # samples: half a cycle of the synthetic curves


def _true_bkps(labels: np.ndarray) -> list[int]:
    return [int(c) for c in np.flatnonzero(np.diff(labels)) + 1] + [len(labels)]


@pytest.fixture(scope="module")
def run():
    Z, labels, names = closed_curves(seed=0)
    seg = CNLPCASegmenter(seed=0, progress=False).fit(Z)
    return Z, labels, names, seg


def _majority_action(seg, labels, lab):
    """Action id of each frame, then the majority action over the frames of label ``lab``."""
    act = np.empty(len(labels), int)
    for s in seg.segments_:
        act[s.start : s.end] = s.action
    return np.bincount(act[labels == lab]).argmax(), act


def test_generator_truth():
    Z, labels, names = closed_curves(order="AB*A", seed=1)
    assert Z.shape == (len(labels), 3) and names == ["A", "B", "kick"]
    assert [int(labels[b - 1]) for b in _true_bkps(labels)] == [0, 1, 2, 0]
    with pytest.raises(ConfigError):
        closed_curves(order="A-B")


def test_period_estimate():
    t = np.arange(2000)
    Z = np.c_[np.cos(2 * np.pi * t / 61.0), np.sin(2 * np.pi * t / 61.0), 0.1 * np.cos(4 * np.pi * t / 61.0)]
    assert abs(estimate_period(Z) - 61.0) <= 1.0
    with pytest.raises(DataError, match="no periodicity"):
        estimate_period(np.outer(np.linspace(0, 1, 500), [1.0, 0.5, 0.2]))


def test_cuts_before_and_after_merging(run):
    Z, labels, _, seg = run
    check_segments(seg.segments_, len(Z))
    check_segments(seg.segments_before_merge_, len(Z))
    true = _true_bkps(labels)
    p, r = precision_recall(true, bkps(seg.segments_), margin=MARGIN)
    assert p >= 0.9 and r >= 0.9, (bkps(seg.segments_), true)
    p0, r0 = precision_recall(true, bkps(seg.segments_before_merge_), margin=MARGIN)
    assert r0 >= 0.9 and p0 <= p
    assert [s.action for s in seg.segments_before_merge_] == list(range(len(seg.segments_before_merge_)))


def test_repeated_behaviour_merges_and_kick_stays_apart(run):
    Z, labels, names, seg = run
    a_lab, kick = names.index("A"), names.index("kick")
    a_action, act = _majority_action(seg, labels, a_lab)
    # both A stretches: most of their frames carry the same action
    first, second = np.flatnonzero(labels == a_lab)[[0, -1]]
    assert act[first + 20] == act[second - 20] == a_action
    kick_action, _ = _majority_action(seg, labels, kick)
    others = {int(_majority_action(seg, labels, lab)[0]) for lab in range(len(names)) if lab != kick}
    assert kick_action not in others
    # every behaviour type its own action
    assert len(others) == len(names) - 1
    assert len(seg.actions_) == len({s.action for s in seg.segments_})
    assert all(isinstance(m, PhaseModel) for m in seg.actions_)
    assert seg.D_.shape == (len(seg.actions_),) * 2
    assert np.all(seg.D_[~np.eye(len(seg.actions_), dtype=bool)] <= seg.D_threshold_)
    assert set(seg.timings_) >= {"segment_s", "merge_s", "total_s"}


def test_action_models_fit_their_data(run):
    Z, _, _, seg = run
    for s in seg.segments_:
        m = seg.actions_[s.action]
        mid = Z[s.start + 30 : s.end - 30]
        if len(mid) > 30:
            # the kick is no circle; the periodic behaviours sit near the noise level (0.02^2)
            assert m.mse(mid) < 0.02, (s, m.mse(mid))


def test_without_merging_every_segment_is_its_own_action():
    Z, _, _ = closed_curves(order="ABA", cycles=3.0, seed=2)
    seg = CNLPCASegmenter(merge=False, progress=False).fit(Z)
    assert len(seg.segments_) == len(seg.segments_before_merge_) >= 3
    assert len(seg.actions_) == len(seg.segments_)


@pytest.mark.parametrize(
    "kw, match",
    [({"alpha": 0.0}, "alpha"), ({"alpha": 1.5}, "alpha"), ({"n": 0}, "'n'"),
     ({"n_init": 3}, "n_init"), ({"symmetrise": "avg"}, "symmetrise")],
)
def test_bad_parameters(kw, match):
    Z, _, _ = closed_curves(order="AB", seed=0)
    with pytest.raises(ConfigError, match=match):
        CNLPCASegmenter(progress=False, **kw).fit(Z)


def test_bad_input():
    Z, _, _ = closed_curves(order="AB", seed=0)
    bad = Z.copy()
    bad[100, 2] = np.nan
    with pytest.raises(DataError, match="NaN or infinite values"):
        CNLPCASegmenter(progress=False).fit(bad)
    with pytest.raises(DataError, match="at least"):
        CNLPCASegmenter(progress=False).fit(Z[:120])
    with pytest.raises(DataError, match=r"shape \(T, 3\)"):
        CNLPCASegmenter(progress=False).fit(Z[:, :2])


@pytest.mark.slow
def test_soccer_session_targets():
    """The default simulated session end to end: z-score -> NLPCA(3) -> segmenter, against its labels."""
    soccer = pytest.importorskip("hoapexp.data.soccer")
    from hoapexp.reduce.nlpca import NLPCA
    from hoapexp.reduce.preprocess import HOAP2_MOTION_JOINTS, Preprocessor

    rec = soccer.SoccerSession(progress=False).load()
    pre = Preprocessor(channels=list(HOAP2_MOTION_JOINTS)).fit(rec)
    X = pre.transform(rec)
    Z = NLPCA(seed=0, progress=False).fit(X).transform(X)
    seg = CNLPCASegmenter(seed=0, progress=False).fit(Z)
    labels = np.asarray(rec.labels)
    p, r = precision_recall(_true_bkps(labels), bkps(seg.segments_), margin=int(0.5 * rec.rate_hz))
    assert p >= 0.95 and r >= 0.95, bkps(seg.segments_)
    majors = [_majority_action(seg, labels, k)[0] for k in range(len(rec.label_names))]
    assert len(set(majors)) == len(rec.label_names)  # each behaviour type its own action, the kick too
    walk = rec.label_names.index("walk")
    runs = [s for s in rec.segments_from_labels() if s[2] == walk]
    _, act = _majority_action(seg, labels, walk)
    assert len(runs) == 2 and len({int(np.bincount(act[a:b]).argmax()) for a, b, _ in runs}) == 1


def test_floor_from_fit_level():
    Z, labels, _ = closed_curves(order="AB", seed=3)
    seg = CNLPCASegmenter(fit_floor=0.5, progress=False).fit(Z)
    # on white noise the fit level is the noise level: the floor stays near the noise variance 0.02^2
    assert 0.5 * 0.02**2 < seg.floor_ < 2 * 0.02**2 and seg.fit_level_ > 0
    p, r = precision_recall(_true_bkps(labels), bkps(seg.segments_), margin=MARGIN)
    assert p == r == 1.0
