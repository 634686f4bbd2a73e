"""MLP decoders as CasADi expressions: equal to NumPy, to torch and to the project's NLPCA/CNLPCA to 1e-10."""

from __future__ import annotations

import casadi
import numpy as np
import pytest
import torch

from hoapexp.errors import DataError
from hoapexp.regen.model.nlpca import (
    curve_casadi,
    curve_numpy,
    mlp_casadi,
    mlp_function,
    mlp_numpy,
    random_mlp,
)


def _numpy_reference(params, X):
    """An independent loop-by-layer evaluation."""
    out = []
    for x in X:
        h = x
        for W, b, act in params:
            h = W @ h + b
            h = np.tanh(h) if act == "tanh" else h
        out.append(h)
    return np.array(out)


@pytest.mark.parametrize(
    "sizes,acts",
    [
        ([3, 25, 20], ["tanh", "linear"]),
        ([2, 3, 3], ["tanh", "linear"]),
        ([4, 6, 5, 2], ["tanh", "tanh", "linear"]),
    ],
)
def test_casadi_equals_numpy(sizes, acts):
    params = random_mlp(sizes, acts, scale=2.0, seed=3)
    X = np.random.default_rng(0).normal(scale=2.0, size=(30, sizes[0]))
    F = mlp_function(params)
    ref = _numpy_reference(params, X)
    np.testing.assert_allclose(mlp_numpy(params, X), ref, rtol=0, atol=1e-12)
    got = np.asarray(F.map(len(X))(X.T)).T
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)
    x = casadi.MX.sym("x", sizes[0])  # MX works too
    np.testing.assert_allclose(
        np.asarray(casadi.Function("f", [x], [mlp_casadi(params, x)])(X[0])).ravel(),
        ref[0],
        rtol=0,
        atol=1e-10,
    )


def test_equals_a_torch_network():
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(3, 25), torch.nn.Tanh(), torch.nn.Linear(25, 20)).double()
    params = [
        (net[0].weight.detach().numpy(), net[0].bias.detach().numpy(), "tanh"),
        (net[2].weight.detach().numpy(), net[2].bias.detach().numpy(), "linear"),
    ]
    Z = np.random.default_rng(1).normal(size=(50, 3))
    with torch.no_grad():
        ref = net(torch.from_numpy(Z)).numpy()
    got = np.asarray(mlp_function(params).map(len(Z))(Z.T)).T
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)


def test_equals_project_nlpca_decoder():
    nlpca_mod = pytest.importorskip("hoapexp.reduce.nlpca")
    rng = np.random.default_rng(2)
    t = np.linspace(0, 4 * np.pi, 200)
    X = np.stack([np.sin(t + k) * (1 + 0.1 * k) for k in range(8)], 1) + 0.01 * rng.normal(size=(200, 8))
    X = (X - X.mean(0)) / X.std(0)
    red = nlpca_mod.NLPCA(hidden=6, max_iter=20, progress=False, seed=0).fit(X)
    Z = red.transform(X)
    F = mlp_function(red.decoder_params())
    np.testing.assert_allclose(np.asarray(F.map(len(Z))(Z.T)).T, red.inverse_transform(Z), rtol=0, atol=1e-10)


def test_curve_equals_project_cnlpca():
    from hoapexp.segment.cnlpca import CNLPCA

    t = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    Z = np.stack([np.cos(t), 0.6 * np.sin(t), 0.3 * np.sin(2 * t)], 1) + 2.0
    net = CNLPCA(max_iter=40, restarts=1, seed=0).fit(Z)
    params = net.decoder_params()
    th = np.linspace(-4, 9, 57)
    ref = net.z(th)
    np.testing.assert_allclose(curve_numpy(params, th), ref, rtol=0, atol=1e-10)
    s = casadi.SX.sym("theta")
    f = casadi.Function("c", [s], [curve_casadi(params, s)])
    np.testing.assert_allclose(np.asarray(f.map(len(th))(th[None, :])).T, ref, rtol=0, atol=1e-10)


def test_bad_params_raise():
    W = np.zeros((4, 3))
    with pytest.raises(DataError, match="activation"):
        mlp_numpy([(W, np.zeros(4), "relu")], np.zeros(3))
    with pytest.raises(DataError, match="do not match"):
        mlp_numpy([(W, np.zeros(3), "tanh")], np.zeros(3))
    with pytest.raises(DataError, match="takes"):
        mlp_function([(W, np.zeros(4), "tanh"), (np.zeros((2, 5)), np.zeros(2), "linear")])
    with pytest.raises(DataError, match="NaN"):
        mlp_function([(W * np.nan, np.zeros(4), "tanh")])
    with pytest.raises(DataError):
        curve_numpy(random_mlp([3, 4, 3], ["tanh", "linear"]), np.zeros(3))
