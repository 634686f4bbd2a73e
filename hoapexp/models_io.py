"""What a segmentation run leaves for regeneration, as plain arrays (``models.npz``, no pickles).

``models.npz`` holds the preprocessing (channels, mean, std), the reducer's decoder and encoder as MLP layer
lists, each abstract action's phase model (the CNLPCA encoder and decoder layers of each cycle action; a
stroke or still action has none), the segments, and which behaviour each action was matched to when labels
were known.
:func:`load_models` turns it back into numpy objects: :class:`MLPPhaseModel` (a PhaseModel) and
:class:`Pipeline` (joint angles <-> latent points).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hoapexp.errors import DataError
from hoapexp.io import save_npz
from hoapexp.segment.base import Segment

Layers = list[tuple[np.ndarray, np.ndarray, str]]


def mlp_forward(layers: Layers, x: np.ndarray) -> np.ndarray:
    """(N, in) -> (N, out) through layers (W (out, in), b (out,), 'tanh' | 'linear')."""
    y = np.asarray(x, float)
    for W, b, act in layers:
        y = y @ W.T + b
        if act == "tanh":
            y = np.tanh(y)
    return y


def _pack(prefix: str, layers: Layers, out: dict) -> None:
    out[f"{prefix}/n"] = np.asarray(len(layers))
    for i, (W, b, act) in enumerate(layers):
        out[f"{prefix}/{i}/W"] = np.asarray(W, float)
        out[f"{prefix}/{i}/b"] = np.asarray(b, float)
        out[f"{prefix}/{i}/act"] = np.asarray(act)


def _unpack(prefix: str, z) -> Layers:
    n = int(z[f"{prefix}/n"])
    return [(z[f"{prefix}/{i}/W"], z[f"{prefix}/{i}/b"], str(z[f"{prefix}/{i}/act"])) for i in range(n)]


@dataclass
class MLPPhaseModel:
    """An abstract action from its CNLPCA layers: z -> [p0, q0] -> theta = atan2(p, q); theta -> z."""

    encoder: Layers
    decoder: Layers

    def theta(self, z: np.ndarray) -> np.ndarray:
        pq = mlp_forward(self.encoder, np.atleast_2d(z))
        return np.arctan2(pq[:, 0], pq[:, 1])

    def z(self, theta: np.ndarray) -> np.ndarray:
        th = np.asarray(theta, float).reshape(-1)
        return mlp_forward(self.decoder, np.stack([np.sin(th), np.cos(th)], 1))

    def reconstruct(self, z: np.ndarray) -> np.ndarray:
        return self.z(self.theta(z))


@dataclass
class Pipeline:
    """Joint angles of ``channels`` (in the recording's unit) <-> scaled features <-> latent points."""

    channels: list[str]
    mean: np.ndarray
    std: np.ndarray
    encoder: Layers
    decoder: Layers
    unit_scale: float = 1.0
    features: str = "angles"

    def _check(self) -> None:
        if self.features != "angles":
            raise DataError("models.npz", f"features '{self.features}' do not map back to joint angles",
                            "segment with preprocess.features=angles to replay actions")

    def encode(self, q: np.ndarray) -> np.ndarray:
        """(N, D) joint angles of ``channels`` -> (N, d) latent points."""
        self._check()
        return mlp_forward(self.encoder, (np.atleast_2d(q) * self.unit_scale - self.mean) / self.std)

    def decode(self, z: np.ndarray) -> np.ndarray:
        """(N, d) latent points -> (N, D) joint angles of ``channels``."""
        self._check()
        return (mlp_forward(self.decoder, np.atleast_2d(z)) * self.std + self.mean) / self.unit_scale


@dataclass
class Models:
    pipeline: Pipeline
    actions: list[MLPPhaseModel | None]
    segments: list[Segment]
    action_labels: dict[int, str]
    rate_hz: float
    source: str


def reducer_layers(reducer) -> tuple[Layers, Layers]:
    """(encoder, decoder) layer lists of a fitted reducer (NLPCA, or a PCA as one linear layer each)."""
    if hasattr(reducer, "decoder_params") and hasattr(reducer, "encoder_params"):
        return reducer.encoder_params(), reducer.decoder_params()
    pca = getattr(reducer, "pca_", None)
    if pca is not None:
        C, mu = pca.components_, pca.mean_
        return [(C, -C @ mu, "linear")], [(C.T, mu, "linear")]
    raise TypeError(f"{type(reducer).__name__} exposes no encoder/decoder parameters")


def save_models(path: str | os.PathLike, pre, reducer, actions, segments: list[Segment],
                joint_names: list[str], rate_hz: float, action_labels: dict[int, str] | None = None,
                source: str = "") -> Path:
    out: dict[str, np.ndarray] = {
        "channels": np.asarray(pre.channels_, dtype=str),
        "mean": np.asarray(pre.mean_, float),
        "std": np.asarray(pre.std_, float),
        "rate_hz": np.asarray(float(rate_hz)),
        "unit_scale": np.asarray(float(getattr(pre, "unit_scale_", 1.0))),
        "features": np.asarray(str(getattr(pre, "features", "angles"))),
        "source": np.asarray(source),
        "segments": np.asarray([(s.start, s.end, s.action) for s in segments], np.int64).reshape(-1, 3),
        "joint_names": np.asarray(joint_names, dtype=str),
    }
    enc, dec = reducer_layers(reducer)
    _pack("reducer/encoder", enc, out)
    _pack("reducer/decoder", dec, out)
    n_actions = len(actions)
    out["n_actions"] = np.asarray(n_actions)
    for a, model in enumerate(actions):
        cycle = model is not None and getattr(model, "kind", "cycle") == "cycle"
        if cycle and hasattr(model, "decoder_params"):
            _pack(f"action{a}/encoder", model.encoder_params(), out)
            _pack(f"action{a}/decoder", model.decoder_params(), out)
    labels = action_labels or {}
    out["action_label_ids"] = np.asarray(sorted(labels), np.int64)
    out["action_label_names"] = np.asarray([labels[k] for k in sorted(labels)], dtype=str)
    return save_npz(path, **out)


def load_models(path: str | os.PathLike) -> Models:
    path = Path(path)
    if not path.exists():
        raise DataError(str(path), "no models.npz here", "give the folder of a segmentation run")
    with np.load(path, allow_pickle=False) as z:
        pipe = Pipeline([str(c) for c in z["channels"]], z["mean"], z["std"],
                        _unpack("reducer/encoder", z), _unpack("reducer/decoder", z),
                        float(z["unit_scale"]) if "unit_scale" in z.files else 1.0,
                        str(z["features"]) if "features" in z.files else "angles")
        actions: list[MLPPhaseModel | None] = []
        for a in range(int(z["n_actions"])):
            if f"action{a}/encoder/n" in z.files:
                enc, dec = _unpack(f"action{a}/encoder", z), _unpack(f"action{a}/decoder", z)
                actions.append(MLPPhaseModel(enc, dec))
            else:
                actions.append(None)
        segs = [Segment(int(a), int(b), int(c)) for a, b, c in z["segments"]]
        labels = {int(k): str(v) for k, v in zip(z["action_label_ids"], z["action_label_names"], strict=True)}
        return Models(pipe, actions, segs, labels, float(z["rate_hz"]), str(z["source"]))


def refit_output(pipeline: Pipeline, z: np.ndarray, q_cmd: np.ndarray, ridge: float = 1e-6) -> Pipeline:
    """The pipeline with its decoder's (linear) output layer refitted by ridge least squares so that the
    latent points ``z`` (N, 3) decode into ``q_cmd`` (N, D)."""
    *hidden, (W, b, act) = pipeline.decoder
    if act != "linear":
        raise DataError("models.npz", "the reducer's decoder does not end in a linear layer")
    z, q_cmd = np.asarray(z, float), np.asarray(q_cmd, float)
    if z.ndim != 2 or q_cmd.shape != (len(z), len(pipeline.channels)) or len(z) < 10:
        raise DataError("recording", f"z {z.shape} and q_cmd {q_cmd.shape} must be (N >= 10, 3), (N, "
                        f"{len(pipeline.channels)}) to refit the decoder")
    H = mlp_forward(hidden, z) if hidden else z
    Y = (q_cmd - pipeline.mean) / pipeline.std
    hm, ym = H.mean(0), Y.mean(0)
    A = (H - hm).T @ (H - hm) + ridge * len(H) * np.eye(H.shape[1])
    W2 = np.linalg.solve(A, (H - hm).T @ (Y - ym)).T
    return Pipeline(list(pipeline.channels), pipeline.mean, pipeline.std, pipeline.encoder,
                    [*hidden, (W2, ym - W2 @ hm, "linear")])
