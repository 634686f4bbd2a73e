"""The segment models (cycle, stroke, still) and the curve segmenter, on synthetic latent sequences."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from ruptures.metrics import precision_recall

from hoapexp.errors import ConfigError, DataError
from hoapexp.segment.base import PhaseModel, bkps, check_segments
from hoapexp.segment.cnlpca import CNLPCA
from hoapexp.segment.curves import CurveSegmenter, same_behaviour_distance
from hoapexp.segment.models import OpenCurve, StillPosture, fit_segment_model
from hoapexp.segment.synthetic import closed_curves

torch.set_num_threads(1)
RNG = np.random.default_rng(0)


def _loop(n: int = 300, cycles: float = 4.0, noise: float = 0.01, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    th = np.linspace(0, 2 * np.pi * cycles, n)
    return np.stack([np.cos(th), np.sin(th), 0.3 * np.sin(2 * th)], 1) + rng.normal(0, noise, (n, 3))


def _true_bkps(labels: np.ndarray) -> list[int]:
    return [int(c) for c in np.flatnonzero(np.diff(labels)) + 1] + [len(labels)]


def test_cnlpca_fits_a_closed_curve_in_six_dimensions():
    Q, _ = np.linalg.qr(RNG.normal(size=(6, 3)))
    Z = _loop(400, noise=0.0) @ Q.T + RNG.normal(0, 0.01, (400, 6))
    net = CNLPCA(seed=0).fit(Z)
    assert net.dim_ == 6 and net.reconstruct(Z).shape == (400, 6)
    assert net.mse(Z) < 5 * 0.01**2
    np.testing.assert_allclose(net.z(net.theta(Z)), net.reconstruct(Z), atol=1e-12)


def test_open_curve_gradient_matches_autograd():
    X = RNG.normal(size=(40, 3))
    m = OpenCurve(weight_decay=1e-3)
    m.dim_ = 3
    p = RNG.normal(size=m.n_params)
    loss, g = m._loss_grad(p, torch.from_numpy(np.ascontiguousarray(X.T)))
    pt = torch.tensor(p, requires_grad=True)
    W1, b1, W2, b2, W3, b3, W4, b4 = m._unpack(pt)
    x = torch.from_numpy(X)
    s = torch.tanh(x @ W1.T + b1) @ W2.T + b2  # the linear one-unit bottleneck
    y = torch.tanh(s @ W3.T + b3) @ W4.T + b4
    ref = ((y - x) ** 2).mean() + 1e-3 * sum((w**2).sum() for w in (W1, W2, W3, W4))
    ref.backward()
    assert abs(float(ref.detach()) - loss) < 1e-12
    np.testing.assert_allclose(g, pt.grad.numpy(), atol=1e-12)


def test_open_curve_follows_an_arc_from_end_to_end():
    t = np.linspace(0, 1, 200)
    arc = np.c_[t, np.sin(2 * t), t**2] + RNG.normal(0, 0.005, (200, 3))
    m = OpenCurve(seed=0).fit(arc)
    assert isinstance(m, PhaseModel) and m.kind == "stroke"
    assert m.mse(arc) < 4 * 0.005**2
    th = m.theta(arc)
    assert th.min() == -np.pi and th.max() == np.pi
    assert abs(np.corrcoef(th, t)[0, 1]) > 0.99  # the position runs along the arc
    np.testing.assert_allclose(m.z(th), m.reconstruct(arc), atol=1e-12)


def test_the_criterion_picks_still_for_a_posture_and_cycle_for_a_loop():
    nets = (lambda: CNLPCA(seed=0), lambda: OpenCurve(seed=0))
    still = RNG.normal(0, 0.01, (150, 3)) + [1.0, 2.0, 3.0]
    m, scores = fit_segment_model(still, 1e-4, *nets)
    assert isinstance(m, StillPosture) and set(scores) == {"cycle", "stroke", "still"}
    np.testing.assert_allclose(m.reconstruct(still), np.tile(still.mean(0), (150, 1)))
    m, _ = fit_segment_model(_loop(), 1e-4, *nets)
    assert m.kind == "cycle"
    m, scores = fit_segment_model(_loop(), 1e-4, *nets, kinds=("still", "stroke"))
    assert m.kind in ("still", "stroke") and "cycle" not in scores


def test_same_behaviour_distance_is_symmetric_and_scale_free():
    A, B = _loop(seed=1), _loop(seed=2) + [3.0, 0.0, 0.0]
    ma, mb = CNLPCA(seed=0).fit(A), CNLPCA(seed=0).fit(B)
    d = same_behaviour_distance(ma, A, ma.mse(A), mb, B, mb.mse(B), 1e-4)
    assert d == pytest.approx(same_behaviour_distance(mb, B, mb.mse(B), ma, A, ma.mse(A), 1e-4))
    assert d > 2.0  # a curve 3 radii away: hundreds of times its own error
    assert same_behaviour_distance(ma, A, ma.mse(A), ma, A, ma.mse(A), 1e-4) == pytest.approx(0.0)
    # the same geometry in other units gives the same distance (the noise floor scaled with it)
    k = 7.0
    ka, kb = CNLPCA(seed=0).fit(k * A), CNLPCA(seed=0).fit(k * B)
    dk = same_behaviour_distance(ka, k * A, ka.mse(k * A), kb, k * B, kb.mse(k * B), 1e-4 * k * k)
    assert dk == pytest.approx(d, abs=0.05)


@pytest.fixture(scope="module")
def synthetic_run():
    Z, labels, names = closed_curves(seed=1)
    return Z, labels, names, CurveSegmenter(rate_hz=30.0, merge_ratio=2.0, progress=False).fit(Z)


def test_curve_segmenter_recovers_the_behaviours(synthetic_run):
    Z, labels, names, seg = synthetic_run
    check_segments(seg.segments_, len(Z))
    check_segments(seg.segments_before_merge_, len(Z))
    p, r = precision_recall(_true_bkps(labels), bkps(seg.segments_), margin=30)
    assert p == 1.0 and r == 1.0
    # one action per behaviour: the two A stretches share one
    assert len(seg.actions_) == len(names)
    a_runs = [s.action for s in seg.segments_ if names[labels[(s.start + s.end) // 2]] == "A"]
    assert len(a_runs) == 2 and len(set(a_runs)) == 1
    assert len(seg.kinds_) == len(seg.actions_) and len(seg.segment_kinds_) == len(seg.segments_)
    assert all(isinstance(m, PhaseModel) for m in seg.actions_)
    est = seg.estimates_
    assert 45 < est["period_s"] * 30 < 75 and est["periodic"]  # the curves' cycles: 50-70 samples
    assert est["noise_std"] > 0 and est["same_behaviour_D"] == pytest.approx(np.log10(2.0))
    D = seg.segment_distances()
    assert D.shape == (len(seg.segments_),) * 2 and np.allclose(D, D.T)


def test_one_behaviour_is_one_segment():
    Z = _loop(1200, cycles=20.0, noise=0.02)
    seg = CurveSegmenter(rate_hz=30.0, progress=False).fit(Z)
    assert len(seg.segments_) == 1 and seg.kinds_ == ["cycle"]


def test_a_stand_between_two_motions_is_a_still_segment():
    stand = np.tile([0.0, 3.0, 0.0], (300, 1)) + RNG.normal(0, 0.01, (300, 3))
    Z = np.concatenate([_loop(300, cycles=5), stand, _loop(300, cycles=5, seed=3) * 0.5 + [3.0, 0.0, 0.0]])
    seg = CurveSegmenter(rate_hz=30.0, progress=False).fit(Z)
    assert [s.start for s in seg.segments_][1:] == pytest.approx([300, 600], abs=15)
    assert seg.segment_kinds_[1] == "still"


def test_bad_input_and_settings():
    with pytest.raises(DataError, match="at least"):
        CurveSegmenter(rate_hz=30.0).fit(_loop(40))
    Z = _loop(600)
    Z[100] = np.nan
    with pytest.raises(DataError, match="NaN"):
        CurveSegmenter(rate_hz=30.0).fit(Z)
    with pytest.raises(DataError, match="shape"):
        CurveSegmenter(rate_hz=30.0).fit(np.zeros(600))
    for kw, key in [({"merge_ratio": 1.0}, "merge_ratio"), ({"kinds": ["still"]}, "kinds"),
                    ({"rate_hz": 0}, "rate_hz"), ({"min_cycles": -1}, "min_cycles"),
                    ({"samples_per_cycle": 4}, "samples_per_cycle"), ({"restarts": 0}, "restarts")]:
        with pytest.raises(ConfigError, match=key):
            CurveSegmenter(**kw).check_params()
