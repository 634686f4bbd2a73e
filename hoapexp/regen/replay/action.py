"""An abstract action replayed through its phase: theta -> CNLPCA decoder -> z -> NLPCA decoder -> joints.

The 20 motion joints come from the decoders (inverse z-scoring included); the robot's other joints (and any
channel the preprocessing dropped) are held at the ``home`` keyframe, giving the 25 canonical targets.

Phase direction: a CNLPCA network may trace its curve either way round in time. :func:`make_replay` measures
the direction on the action's own segments and folds it into the curve's layers (the sign of the sine input
and output), so that the replay's theta always *increases* with time, as the optimisers' interval
``(theta_{t-1}, theta_{t-1} + eps_theta]`` assumes. The phase rate is the action's own mean phase speed on
its segments (unwrapped theta over time), in rad/s.

Re-timing (``retime``, the default of task=regen): the CNLPCA phase of a real action need not advance evenly
in time, so a constant-rate replay of it plays parts of the cycle too fast; :mod:`hoapexp.regen.replay.retime`
refits the curve with a phase uniform in time on the action's steady cycles, at their phase rate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hoapexp.errors import DataError
from hoapexp.models_io import Layers, MLPPhaseModel, Pipeline, mlp_forward, refit_output
from hoapexp.segment.base import Segment


def flip_phase(model: MLPPhaseModel) -> MLPPhaseModel:
    """The same curve traced the other way round: theta' = -theta (sin flips sign, cos does not)."""
    enc = [(W.copy(), b.copy(), a) for W, b, a in model.encoder]
    W, b, a = enc[-1]
    W[0], b[0] = -W[0], -b[0]  # output p0 -> -p0: atan2(-p, q) = -atan2(p, q)
    dec = [(W.copy(), b.copy(), a) for W, b, a in model.decoder]
    W0 = dec[0][0]
    W0[:, 0] = -W0[:, 0]  # input [sin, cos] -> [-sin, cos]
    return MLPPhaseModel(enc, dec)


def action_segments(segments: list[Segment], action: int) -> list[Segment]:
    return [s for s in segments if s.action == action]


def measure_phase(
    model: MLPPhaseModel, Z: np.ndarray, segments: list[Segment], rate_hz: float, min_len: int = 10
) -> tuple[int, float]:
    """(direction +1/-1, mean phase speed rad/s >= 0) of the action on its segments' latent points Z (T, 3).

    The speed is the length-weighted mean of (unwrapped theta at the end - at the start) / duration.
    """
    num, den = 0.0, 0.0
    for s in segments:
        if s.end - s.start < min_len:
            continue
        th = np.unwrap(model.theta(Z[s.start : s.end]))
        num += th[-1] - th[0]
        den += (s.end - s.start - 1) / rate_hz
    if den <= 0:
        raise DataError("action segments", f"no segment of at least {min_len} frames to measure the phase on")
    speed = num / den
    if abs(speed) < 1e-6:
        raise DataError(
            "action segments",
            "the action's phase does not advance along its segments",
            "choose a periodic action",
        )
    return (1 if speed > 0 else -1), float(abs(speed))


@dataclass
class ActionReplay:
    """Decoders of one action and the robot's joint layout.

    Attributes:
        pipeline: NLPCA (joint channels <-> latent), channels a subset of ``joint_names``.
        curve: the action's phase model, theta increasing with time (see module docstring).
        joint_names: the robot's 25 canonical joints; home, q_lower, q_upper: (25,) in that order.
        phase_rate: the action's own phase speed, rad/s; theta0: the phase the walk starts at.
        z_data: (N, 3) the action's latent points (for figures); theta_data (N,) their phases.
        frames: (N,) the recording frames of z_data when the curve was re-timed (its steady cycles;
            theta_data then holds their re-timed phases), else None.
        offset: a deformation of the curve (:class:`~hoapexp.regen.replay.cycle.CycleOffset`: a faster
            gait's new closed curve), added to every curve point; None: the curve as it is.
        lead_in: (n, 25) the recorded setting-off (:func:`recorded_start`): the commands a run plays after
            its blend from home and before the phase takes over at ``theta0``; None: the phase starts at
            once.
    """

    pipeline: Pipeline
    curve: MLPPhaseModel
    joint_names: list[str]
    home: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    phase_rate: float
    theta0: float
    z_data: np.ndarray
    theta_data: np.ndarray
    frames: np.ndarray | None = None
    offset: object | None = None
    lead_in: np.ndarray | None = None

    def __post_init__(self):
        missing = [c for c in self.pipeline.channels if c not in self.joint_names]
        if missing:
            raise DataError(
                "models.npz",
                f"channels not joints of the robot: {', '.join(missing[:5])}",
                "segment a recording of this robot",
            )
        self._cols = np.array([self.joint_names.index(c) for c in self.pipeline.channels])

    @property
    def channel_cols(self) -> np.ndarray:
        """Indices of the decoded channels among the 25 canonical joints."""
        return self._cols

    def z_of_theta(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phases -> (N, 3) points on the action's curve (deformed by ``offset``, if any)."""
        th = np.atleast_1d(np.asarray(theta, float))
        z = self.curve.z(th)
        return z if self.offset is None else z + self.offset.numpy(th)

    def targets_from_z(self, z: np.ndarray) -> np.ndarray:
        """(N, 3) latent points -> (N, 25) joint targets (clipped to the joint ranges)."""
        q = np.tile(self.home, (len(np.atleast_2d(z)), 1))
        q[:, self._cols] = self.pipeline.decode(np.atleast_2d(z))
        return np.clip(q, self.q_lower, self.q_upper)

    def targets_from_theta(self, theta: np.ndarray) -> np.ndarray:
        """(N,) phases -> (N, 25) joint targets."""
        return self.targets_from_z(self.z_of_theta(theta))

    def channel_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(D,), (D,) joint limits of the decoded channels (for the latent optimiser)."""
        return self.q_lower[self._cols].copy(), self.q_upper[self._cols].copy()

    def decoder_layers(self) -> Layers:
        return self.pipeline.decoder

    def curve_layers(self) -> Layers:
        return self.curve.decoder


def closest_phase(
    replay_curve: MLPPhaseModel, pipeline: Pipeline, cols: np.ndarray, home: np.ndarray, n: int = 720
) -> float:
    """The phase in [0, 2 pi) whose decoded posture is nearest (joint RMS) to ``home``: the walk starts
    there so that the blend from home is shortest."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    q = pipeline.decode(replay_curve.z(th))
    d = np.sum((q - home[cols]) ** 2, axis=1)
    return float(th[int(np.argmin(d))])


def make_replay(
    pipeline: Pipeline,
    model: MLPPhaseModel,
    Z: np.ndarray,
    segments: list[Segment],
    action: int,
    rate_hz: float,
    joint_names: list[str],
    home: np.ndarray,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    start: str = "home",
    retime: dict | None = None,
) -> ActionReplay:
    """Build the replay of ``action`` from a segmentation's pipeline, phase model, latent points Z (T, 3)
    and segments. ``start``: "home" (the phase nearest the home posture) or "data" (the phase of the
    action's first frame). ``retime``: keyword arguments of :func:`hoapexp.regen.replay.retime.retime_curve`
    (the curve re-timed and refitted on the steady cycles, the phase rate theirs), or None (the action's
    CNLPCA curve as it is, at its mean phase speed over the whole segments)."""
    segs = action_segments(segments, action)
    if not segs:
        raise DataError("models.npz", f"action {action} has no segment")
    direction, speed = measure_phase(model, Z, segs, rate_hz)
    curve = model if direction > 0 else flip_phase(model)
    zd = np.concatenate([Z[s.start : s.end] for s in segs])
    frames = theta_data = None
    if retime is not None:
        from hoapexp.regen.replay.retime import retime_curve

        rt = retime_curve(curve, Z, segs, rate_hz, **retime)
        curve, speed, zd, frames, theta_data = rt.curve, rt.rate, Z[rt.frames], rt.frames, rt.phi
    cols = np.array([list(joint_names).index(c) for c in pipeline.channels])
    if start == "home":
        theta0 = closest_phase(curve, pipeline, cols, np.asarray(home, float))
    else:
        theta0 = float(curve.theta(Z[segs[0].start][None])[0])
    return ActionReplay(
        pipeline,
        curve,
        list(joint_names),
        np.asarray(home, float),
        np.asarray(q_lower, float),
        np.asarray(q_upper, float),
        speed,
        theta0,
        zd,
        curve.theta(zd) if theta_data is None else theta_data,
        frames,
    )


def recorded_start(replay: ActionReplay, rec, segments: list[Segment], action: int, control_dt: float
                   ) -> ActionReplay:
    """The replay setting off as the recording did. For each of the action's segments with a steady cycle
    (the re-timed ``replay.frames``), its setting-off runs from the stillest frame (the smallest change of
    the recorded commands, the latest of equals) between the start of the segment before it and its first
    steady frame, up to that frame: the robot standing, then under way. Of those, the one that starts
    nearest ``home`` gives ``lead_in`` (the recorded commands, ``q_cmd`` or else ``q``; the robot's other
    joints at home) and ``theta0`` (the re-timed phase of its last frame). The walk then enters its cycle
    with the momentum the recorded setting-off gave it, not from standing still. ``lead_in`` has one row
    per control step of ``control_dt`` s (the recording resampled linearly where its rate differs).

    Raises DataError when the replay is not re-timed (no steady frames) or the recording is not the one
    segmented."""
    if replay.frames is None:
        raise DataError("regen.start", "a recorded start needs the re-timed curve's steady cycles",
                        "set regen.retime.enabled=true or regen.start=home")
    T = rec.n_samples
    if segments and segments[-1].end != T:
        raise DataError("recording", f"{T} samples, the segmentation {segments[-1].end}",
                        "regenerate from the recording that was segmented (or regen.start=home)")
    src = rec.q_cmd if rec.q_cmd is not None else rec.q
    pairs = [(j, rec.joint_names.index(n)) for j, n in enumerate(replay.joint_names) if n in rec.joint_names]
    Q = np.tile(replay.home, (T, 1))
    Q[:, [j for j, _ in pairs]] = src[:, [c for _, c in pairs]]
    speed = np.r_[np.sqrt(np.sum(np.diff(Q, axis=0) ** 2, axis=1)), np.inf]
    best = None
    for n, sg in enumerate(segments):
        inside = np.flatnonzero((replay.frames >= sg.start) & (replay.frames < sg.end))
        if sg.action != action or len(inside) == 0:
            continue
        lo, f = segments[n - 1].start if n else sg.start, int(replay.frames[inside[0]])
        a = f - 1 - int(np.argmin(speed[lo:f][::-1])) if f > lo else f
        dist = float(np.sqrt(np.mean((Q[a] - replay.home) ** 2)))
        if best is None or dist < best[0]:
            best = (dist, a, f, int(inside[0]))
    if best is None:
        raise DataError("regen.start", f"action {action} has no steady cycle to set off into",
                        "regen.start=home")
    _, a, f, i = best
    n = int(round((f - a) * rec.dt / control_dt))
    t = a + np.arange(n) * control_dt / rec.dt
    lead = np.stack([np.interp(t, np.arange(T), Q[:, j]) for j in range(Q.shape[1])], axis=1)
    lead = np.clip(lead, replay.q_lower, replay.q_upper)
    return replace(replay, lead_in=lead, theta0=float(np.mod(replay.theta_data[i], 2 * np.pi)))


def command_decoder(pipeline: Pipeline, q: np.ndarray, q_cmd: np.ndarray, ridge: float = 1e-6) -> Pipeline:
    """The pipeline with its decoder's output layer refitted (ridge least squares) so that it decodes the
    latent point of a measured posture ``q`` (N, D) into the *command* ``q_cmd`` (N, D) that produced it.

    Why: a segmentation sees measured joint angles, which lag the position servo's targets; replaying them
    as targets lags twice (on the soccer session, replaying the measured walk falls, its commands walk).
    The encoder, the latent space and the action's curve are unchanged. Needs a decoder whose last layer
    is linear (NLPCA's and PCA's are)."""
    q, q_cmd = np.asarray(q, float), np.asarray(q_cmd, float)
    if q.shape != q_cmd.shape or q.ndim != 2 or q.shape[1] != len(pipeline.channels) or len(q) < 10:
        raise DataError("recording", f"q {q.shape} and q_cmd {q_cmd.shape} must be (N >= 10, "
                        f"{len(pipeline.channels)}) for the command decoder")
    return refit_output(pipeline, pipeline.encode(q), q_cmd, ridge)


def mlp(layers: Layers, x: np.ndarray) -> np.ndarray:
    """Re-export of the layer evaluation, for callers that hold raw layers."""
    return mlp_forward(layers, x)
