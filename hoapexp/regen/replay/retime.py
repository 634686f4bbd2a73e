"""The action's curve refitted for replay: phase uniform in time, on the steady part of its segments.

Why: the CNLPCA phase of the soccer walk does not advance evenly in time (its rate on the walk segments
has a standard deviation near its mean) and its decoder has 3 hidden units, so a replay at a constant
phase rate plays parts of the cycle too fast and others too slow, through a curve that misses the
postures by 0.03 rad RMS even on steady frames. :func:`retime_curve` keeps the action's own phase to find
the cycles (the frames where the unwrapped phase passes theta_ref + 2 pi k), re-times each cycle linearly
in time (phi), and fits a wider curve ``[sin phi, cos phi] -> z`` (and its encoder ``z -> [sin, cos]``) on
those frames: still an MLPPhaseModel, decoded through the NLPCA decoder, so the optimisers see the same
kind of curve. Starts and stops (``margin_s`` at both ends of each segment) are left out: their shorter
steps would shrink the steady cycle's average.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from hoapexp.errors import DataError
from hoapexp.models_io import MLPPhaseModel, Pipeline, refit_output
from hoapexp.seeds import child_seed
from hoapexp.segment.base import Segment


@dataclass
class Retimed:
    """curve: the refitted MLPPhaseModel (phi increasing with time); frames (N,) recording indices of the
    steady cycles; phi (N,) their re-timed phases (unwrapped, per segment); rate: 2 pi / the mean cycle
    period, rad/s; n_cycles: cycles used."""

    curve: MLPPhaseModel
    frames: np.ndarray
    phi: np.ndarray
    rate: float
    n_cycles: int


def steady_cycles(
    curve: MLPPhaseModel, Z: np.ndarray, segments: list[Segment], rate_hz: float, margin_s: float,
    period_tol: float = 0.1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames (N,), re-timed phases (N,) and the periods (C,) s of the whole cycles in the steady part of
    ``segments`` (those within ``period_tol`` of the median period); ``curve``'s phase must increase with
    time (see :func:`hoapexp.regen.replay.action.make_replay`)."""
    m = int(round(margin_s * rate_hz))
    frames, phis, periods = [], [], []
    # one reference phase for every segment: each cycle then starts at the same posture (a reference per
    # segment would shift the segments' re-timed phases against each other by the curve's unevenness)
    ref = 0.0
    for s in segments:
        a, b = s.start + m, s.end - m
        if b - a < 10:
            continue
        th = np.unwrap(curve.theta(Z[a:b]))
        # the phase wobbles: a cycle ends where the running maximum first passes the next multiple
        run = np.maximum.accumulate(th)
        k_of = np.floor((run - ref) / (2 * np.pi)).astype(int)
        starts = np.flatnonzero(np.diff(k_of) > 0) + 1
        for c0, c1 in zip(starts[:-1], starts[1:], strict=True):
            n = c1 - c0
            frames.append(np.arange(a + c0, a + c1))
            phis.append(ref + 2 * np.pi * (k_of[c0] + np.arange(n) / n))
            periods.append(n / rate_hz)
    if not periods:
        raise DataError(
            "action segments",
            f"no whole cycle in the steady part of the segments (margin {margin_s} s)",
            "lower regen.retime.margin_s or set regen.retime.enabled=false",
        )
    # cycles much longer or shorter than the typical one are starts, stops or pauses, not the steady gait
    periods = np.array(periods)
    keep = np.abs(periods / np.median(periods) - 1.0) <= period_tol
    return (np.concatenate([f for f, k in zip(frames, keep, strict=True) if k]),
            np.concatenate([p for p, k in zip(phis, keep, strict=True) if k]), periods[keep])


def _fit(x: np.ndarray, y: np.ndarray, hidden: int, seed: int, iters: int) -> list:
    """A tanh MLP x (N, i) -> y (N, o), one hidden layer, full-batch L-BFGS; layers in models_io's form."""
    g = torch.Generator().manual_seed(seed)
    X = torch.as_tensor(x, dtype=torch.float64)
    Y = torch.as_tensor(y, dtype=torch.float64)
    W1 = (torch.randn(hidden, x.shape[1], generator=g, dtype=torch.float64) * 1.0).requires_grad_()
    b1 = (torch.randn(hidden, generator=g, dtype=torch.float64) * 0.5).requires_grad_()
    W2 = torch.zeros(y.shape[1], hidden, dtype=torch.float64, requires_grad=True)
    b2 = Y.mean(0).clone().requires_grad_()
    params = [W1, b1, W2, b2]
    opt = torch.optim.LBFGS(params, max_iter=iters, line_search_fn="strong_wolfe", tolerance_grad=1e-10)

    def closure():
        opt.zero_grad()
        pred = torch.tanh(X @ W1.T + b1) @ W2.T + b2
        loss = ((pred - Y) ** 2).mean() + 1e-6 * (W1.square().mean() + W2.square().mean())
        loss.backward()
        return loss

    opt.step(closure)
    d = lambda t: t.detach().numpy().copy()  # noqa: E731
    return [(d(W1), d(b1), "tanh"), (d(W2), d(b2), "linear")]


def retime_curve(
    curve: MLPPhaseModel,
    Z: np.ndarray,
    segments: list[Segment],
    rate_hz: float,
    margin_s: float = 1.5,
    hidden: int = 12,
    period_tol: float = 0.1,
    seed: int = 0,
    iters: int = 300,
) -> Retimed:
    """The re-timed curve of the module docstring, fitted on the steady cycles of ``segments``."""
    frames, phi, periods = steady_cycles(curve, Z, segments, rate_hz, margin_s, period_tol)
    sc = np.stack([np.sin(phi), np.cos(phi)], 1)
    dec = _fit(sc, Z[frames], hidden, child_seed(seed, 0), iters)
    enc = _fit(Z[frames], sc, hidden, child_seed(seed, 1), iters)
    return Retimed(MLPPhaseModel(enc, dec), frames, phi, float(2 * np.pi / periods.mean()), len(periods))


def curve_decoder(pipeline: Pipeline, z: np.ndarray, q_cmd: np.ndarray, refine_iters: int = 300) -> Pipeline:
    """The NLPCA decoder fitted to decode the re-timed curve's points ``z`` (N, 3) into the servo commands
    ``q_cmd`` (N, D) the robot was sent at those frames: the output layer by ridge least squares, then (when
    ``refine_iters`` > 0) every decoder layer refined from there by full-batch L-BFGS on the same pairs.

    Why: the plain replay is very sensitive to small joint errors (on the soccer walk a 0.0045 rad RMS
    command error from the frame-wise command decoder left the gyro's pitch RMS at 3.5x the gait's own;
    0.0023 rad brought it to 1.4x). The encoder and the latent space are unchanged."""

    pipe = refit_output(pipeline, z, q_cmd)
    if refine_iters <= 0:
        return pipe
    if any(a not in ("tanh", "linear") for _, _, a in pipe.decoder):
        raise DataError("models.npz", "the reducer's decoder has a layer that is not tanh or linear")
    params = [torch.tensor(np.ascontiguousarray(x), dtype=torch.float64).requires_grad_()
              for W, b, _ in pipe.decoder for x in (W, b)]
    acts = [a for _, _, a in pipe.decoder]
    X = torch.as_tensor(np.asarray(z, float))
    Y = torch.as_tensor((np.asarray(q_cmd, float) - pipe.mean) / pipe.std)
    opt = torch.optim.LBFGS(params, max_iter=refine_iters, line_search_fn="strong_wolfe")

    def forward():
        h = X
        for i, a in enumerate(acts):
            h = h @ params[2 * i].T + params[2 * i + 1]
            h = torch.tanh(h) if a == "tanh" else h
        return h

    def closure():
        opt.zero_grad()
        loss = ((forward() - Y) ** 2).mean()
        loss.backward()
        return loss

    opt.step(closure)
    d = [p.detach().numpy().copy() for p in params]
    layers = [(d[2 * i], d[2 * i + 1], a) for i, a in enumerate(acts)]
    return Pipeline(list(pipe.channels), pipe.mean, pipe.std, pipe.encoder, layers)
