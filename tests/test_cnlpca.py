"""CNLPCA (circular bottleneck) and the cylindrical phase embedding on noisy closed curves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hoapexp.errors import ConfigError, DataError
from hoapexp.segment.base import PhaseModel
from hoapexp.segment.cnlpca import CNLPCA
from hoapexp.segment.lbfgs import lbfgs
from hoapexp.segment.phase_embedding import PhaseEmbedding

torch.set_num_threads(1)
NOISE = 0.02


def _ellipse(n: int = 240, cycles: float = 4.0, noise: float = NOISE, seed: int = 0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi * cycles, n, endpoint=False)
    clean = np.c_[1.5 * np.cos(t), np.sin(t) + 0.3 * np.cos(2 * t), 0.4 * np.sin(2 * t)] + [0.5, -1.0, 2.0]
    return clean + rng.normal(0, noise, clean.shape), clean


def _apply(layers, x: np.ndarray) -> np.ndarray:
    h = x.T
    for W, b, act in layers:
        h = W @ h + b[:, None]
        h = np.tanh(h) if act == "tanh" else h
    return h.T


@pytest.fixture(scope="module")
def fitted():
    Z, clean = _ellipse()
    return Z, clean, CNLPCA(restarts=3, seed=0).fit(Z)


def test_gradient_matches_autograd():
    Z, _ = _ellipse(50)
    m = CNLPCA(weight_decay=1e-3)
    rng = np.random.default_rng(1)
    p = rng.normal(size=m.n_params)
    xt = torch.from_numpy(np.ascontiguousarray(Z.T))
    loss, g = m._loss_grad(p, xt)
    pt = torch.tensor(p, requires_grad=True)
    W1, b1, W2, b2, W3, b3, W4, b4 = m._unpack(pt)
    x = torch.from_numpy(Z)
    pq0 = torch.tanh(x @ W1.T + b1) @ W2.T + b2
    pq = pq0 / torch.sqrt((pq0**2).sum(1, keepdim=True) + 1e-12)
    y = torch.tanh(pq @ W3.T + b3) @ W4.T + b4
    ref = ((y - x) ** 2).mean() + 1e-3 * sum((w**2).sum() for w in (W1, W2, W3, W4))
    ref.backward()
    assert abs(float(ref.detach()) - loss) < 1e-12
    np.testing.assert_allclose(g, pt.grad.numpy(), atol=1e-12)


def test_recovers_noisy_ellipse(fitted):
    Z, clean, m = fitted
    assert isinstance(m, PhaseModel)
    # a curve fit absorbs the noise along the curve: about 2/3 of noise^2 per coordinate remains
    assert 0.3 * NOISE**2 < m.mse(Z) < 1.5 * NOISE**2, m.mse(Z)
    # the learned curve lies on the clean one: distance of its points to a dense sampling of the truth
    _, dense = _ellipse(4000, cycles=1.0, noise=0.0)
    R = m.z(np.linspace(-np.pi, np.pi, 200))
    gap = np.sqrt(((R[:, None, :] - dense[None]) ** 2).sum(-1)).min(1)
    # (3 tanh units cannot draw this bent ellipse exactly: about one noise level of misfit remains)
    assert gap.mean() < 1.5 * NOISE and gap.max() < 4 * NOISE, (gap.mean(), gap.max())


def test_theta_monotone_along_the_cycle(fitted):
    Z, _, m = fitted
    th = m.theta(Z)
    assert th.shape == (len(Z),) and np.all(np.abs(th) <= np.pi)
    d = np.diff(np.unwrap(th))
    assert (np.sign(d) == np.sign(np.median(d))).mean() > 0.97
    # four cycles in, four turns of theta out
    assert abs(abs(np.unwrap(th)[-1] - th[0]) - 2 * np.pi * 4 * (1 - 1 / 240)) < 0.5


def test_z_of_theta_and_params_are_exact(fitted):
    Z, _, m = fitted
    th = m.theta(Z)
    np.testing.assert_allclose(m.z(th), m.reconstruct(Z), atol=1e-10)
    pq = np.c_[np.sin(th), np.cos(th)]
    np.testing.assert_allclose(_apply(m.decoder_params(), pq), m.z(th), atol=1e-10)
    pq0 = _apply(m.encoder_params(), Z)
    np.testing.assert_allclose(np.arctan2(pq0[:, 0], pq0[:, 1]), th, atol=1e-10)
    assert [a for *_, a in m.decoder_params()] == ["tanh", "linear"]


def test_warm_start_continues(fitted):
    Z, _, m = fitted
    Z2, _ = _ellipse(300, cycles=5, seed=5)
    before = m.params_.copy()
    m2 = CNLPCA(warm_iter=5).set_params_from(m).fit(Z2, warm_start=True)
    assert m2.n_iter_ <= 5 and np.allclose(m2.mean_, m.mean_)
    assert np.abs(m2.params_ - before).max() < 0.5  # stayed near the fitted weights
    assert m2.mse(Z2) < 1.5 * NOISE**2


def test_bad_input():
    with pytest.raises(DataError, match="not fitted"):
        CNLPCA().theta(np.zeros((3, 3)))
    with pytest.raises(DataError, match=r"shape \(N, d\)"):
        CNLPCA().fit(np.zeros(30))
    with pytest.raises(DataError, match=r"2-D points for a net of 3-D"):
        CNLPCA().fit(_ellipse(40)[0]).fit(np.zeros((30, 2)), warm_start=True)
    with pytest.raises(DataError, match=r"shape \(N, 3\)"):
        CNLPCA().fit(_ellipse(40)[0]).theta(np.zeros((30, 2)))
    Z, _ = _ellipse(40)
    Z[5, 1] = np.nan
    with pytest.raises(DataError, match="NaN"):
        CNLPCA().fit(Z)
    with pytest.raises(ConfigError):
        CNLPCA(hidden=0).fit(_ellipse(40)[0])


def test_phase_embedding_on_ellipse():
    Z, clean = _ellipse()
    m = PhaseEmbedding(harmonics=4).fit(Z)
    assert isinstance(m, PhaseModel)
    d = np.diff(np.unwrap(m.theta(Z)))
    assert (np.sign(d) == np.sign(np.median(d))).mean() > 0.9
    assert m.mse(Z) < 0.01  # the cylindrical angle is not the nearest-point phase: looser than CNLPCA
    np.testing.assert_allclose(m.z(m.theta(Z)), m.reconstruct(Z))
    with pytest.raises(DataError, match="do not turn"):
        PhaseEmbedding().fit(np.outer(np.linspace(0, 1, 50), [1.0, 2.0, 3.0]))


def test_lbfgs_rosenbrock():
    def fg(x):
        a, b = x
        f = (1 - a) ** 2 + 100 * (b - a * a) ** 2
        return f, np.array([-2 * (1 - a) - 400 * a * (b - a * a), 200 * (b - a * a)])

    x, f, it = lbfgs(fg, np.array([-1.2, 1.0]), max_iter=500)
    np.testing.assert_allclose(x, [1.0, 1.0], atol=1e-5)
    assert f < 1e-10 and it < 500
