"""Preprocessing, PCA and NLPCA reducers: z-scoring, constant channels, NLPCA vs PCA, determinism, export."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.reduce.nlpca import NLPCA
from hoapexp.reduce.pca import PCAReducer
from hoapexp.reduce.preprocess import HOAP2_MOTION_JOINTS, Preprocessor
from hoapexp.reduce.report import joint_space_rmse

torch.set_num_threads(1)


def _rec(T: int = 200, constant: bool = False, nan: bool = False) -> Recording:
    rng = np.random.default_rng(0)
    names = list(HOAP2_MOTION_JOINTS) + ["neck_joint_1"]
    q = rng.normal(0.1, 0.3, (T, len(names)))
    q[:, -1] = 0.25 if constant else q[:, -1]
    if nan:
        q[17, 3] = np.nan
    return Recording(t=np.arange(T) * 0.01, q=q, joint_names=names, dt=0.01, source="test.npz")


def _manifold(T: int = 800, seed: int = 0) -> np.ndarray:
    """A curved 2-D sheet in 20-D: PCA(3) cannot flatten it."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1, 1, (T, 2))
    feats = np.c_[u, np.sin(2.5 * u[:, :1]), np.cos(2.5 * u[:, 1:]), u[:, :1] * u[:, 1:], u[:, :1] ** 2]
    X = np.tanh(feats @ rng.normal(size=(6, 20))) + 0.01 * rng.normal(size=(T, 20))
    return (X - X.mean(0)) / X.std(0)


def _apply(layers, x: np.ndarray) -> np.ndarray:
    h = x.T
    for W, b, act in layers:
        h = W @ h + b[:, None]
        h = np.tanh(h) if act == "tanh" else h
    return h.T


def test_preprocessor_picks_and_zscores():
    rec = _rec()
    pre = Preprocessor(channels=list(HOAP2_MOTION_JOINTS)).fit(rec)
    X = pre.transform(rec)
    assert X.shape == (200, 20) and pre.channels_ == list(HOAP2_MOTION_JOINTS)
    np.testing.assert_allclose(X.mean(0), 0, atol=1e-12)
    np.testing.assert_allclose(X.std(0), 1, atol=1e-12)
    np.testing.assert_allclose(pre.inverse_transform(X), rec.q[:, :20], atol=1e-12)
    assert Preprocessor().fit(rec).transform(rec.q).shape == (200, 21)


def test_preprocessor_drops_constant_channel_and_says_so(caplog):
    """The loader warns about a channel that never changes; the preprocessing drops it and logs that."""
    rec = _rec(constant=True)
    with caplog.at_level("INFO", logger="hoapexp"):
        pre = Preprocessor().fit(rec)
    assert "dropped 1 constant channel(s): neck_joint_1" in caplog.text
    assert "neck_joint_1" not in pre.channels_ and pre.dropped_ == ["neck_joint_1"]
    assert np.isfinite(pre.transform(rec)).all()
    with pytest.raises(DataError, match="never change: neck_joint_1"):
        Preprocessor(drop_constant=False).fit(rec)


def test_preprocessor_bad_input():
    with pytest.raises(DataError, match="NaN or infinite values in 'lleg_joint_4'"):
        Preprocessor().fit(_rec(nan=True))
    with pytest.raises(DataError, match="not in the recording: head"):
        Preprocessor(channels=["head"]).fit(_rec())


def test_pca_roundtrip_and_errors():
    X = _manifold(300)
    p = PCAReducer(3).fit(X)
    Z = p.transform(X)
    assert Z.shape == (300, 3)
    np.testing.assert_allclose(_apply(p.encoder_params(), X), Z, atol=1e-10)
    np.testing.assert_allclose(_apply(p.decoder_params(), Z), p.inverse_transform(Z), atol=1e-10)
    with pytest.raises(ConfigError):
        PCAReducer(25).fit(X)
    X[3, 3] = np.nan
    with pytest.raises(DataError, match="NaN"):
        PCAReducer(3).fit(X)


@pytest.fixture(scope="module")
def fitted():
    X = _manifold()
    return X, NLPCA(hidden=25, max_iter=300, seed=3, progress=False).fit(X)


def test_nlpca_beats_pca_on_curved_manifold(fitted):
    X, m = fitted
    pca = PCAReducer(3).fit(X)
    assert m.reconstruction_error_ < 0.5 * pca.reconstruction_error_, (m.reconstruction_error_,
                                                                       pca.reconstruction_error_)
    Z = m.transform(X)
    assert Z.shape == (len(X), 3)
    np.testing.assert_allclose(np.mean((m.inverse_transform(Z) - X) ** 2), m.reconstruction_error_, rtol=1e-9)


def test_nlpca_deterministic_for_a_seed(fitted):
    X, m = fitted
    m2 = NLPCA(hidden=25, max_iter=300, seed=3, progress=False).fit(X)
    np.testing.assert_array_equal(m.transform(X), m2.transform(X))
    m3 = NLPCA(hidden=25, max_iter=300, seed=4, progress=False).fit(X)
    assert not np.allclose(m.transform(X), m3.transform(X))


def test_nlpca_params_are_exact(fitted):
    X, m = fitted
    enc, dec = m.encoder_params(), m.decoder_params()
    assert [a for *_, a in enc] == ["tanh", "linear"]
    assert dec[0][0].shape == (25, 3) and dec[1][0].shape == (20, 25)
    Z = m.transform(X)
    np.testing.assert_allclose(_apply(enc, X), Z, atol=1e-10)
    np.testing.assert_allclose(_apply(dec, Z), m.inverse_transform(Z), atol=1e-10)


def test_joint_space_rmse():
    rec = _rec()
    pre = Preprocessor().fit(rec)
    X = pre.transform(rec)
    full = PCAReducer(21).fit(X)
    assert joint_space_rmse(pre, full, X) < 1e-10
    r3 = joint_space_rmse(pre, PCAReducer(3).fit(X), X)
    # white noise of std 0.3 rad: 3 of 21 components leave most of it
    assert 0.2 < r3 < 0.3
    assert joint_space_rmse(pre, PCAReducer(3).fit(X), X, per_channel=True).shape == (21,)


def test_nlpca_bad_config():
    X = _manifold(50)
    with pytest.raises(ConfigError):
        NLPCA(n_components=30, progress=False).fit(X)
    with pytest.raises(ConfigError):
        NLPCA(hidden=0, progress=False).fit(X)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(DataError):
            NLPCA(progress=False).fit(X[:, :, None])


def test_pca_kaiser_selection_keeps_the_components_above_the_mean_variance():
    rng = np.random.default_rng(0)
    strong = rng.normal(size=(2000, 5)) * [5.0, 4.0, 3.0, 2.5, 2.0]
    X = np.c_[strong, 0.05 * rng.normal(size=(2000, 15))] @ np.linalg.qr(rng.normal(size=(20, 20)))[0]
    red = PCAReducer(selection="kaiser").fit(X)
    assert red.n_components_ == 5 and red.transform(X).shape == (2000, 5)
    one = np.c_[10 * rng.normal(size=(2000, 1)), 0.05 * rng.normal(size=(2000, 9))]
    assert PCAReducer(selection="kaiser").fit(one).n_components_ == 3  # at least n_components
    assert PCAReducer().fit(X).n_components_ == 3
    with pytest.raises(ConfigError, match="selection"):
        PCAReducer(selection="broken-stick").fit(X)
