"""The replay of a segmentation run's action: which action, its (re-timed) curve on the robot, and the decoder
of latent points into the servo commands that produced the recorded postures."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hoapexp.errors import DataError
from hoapexp.regen.replay.action import ActionReplay, command_decoder, make_replay, recorded_start
from hoapexp.regen.replay.retime import curve_decoder

log = logging.getLogger("hoapexp")


def choose_action(models, requested: int | str | None, folder: Path) -> int:
    """The requested action (an id, or the behaviour it is matched to), else the one matched to "walk", else
    the one with the most frames."""
    present = sorted({sg.action for sg in models.segments})
    usable = [a for a in present if a < len(models.actions) and models.actions[a] is not None]
    if isinstance(requested, str):
        named = [a for a, name in models.action_labels.items() if name == requested and a in usable]
        if not named:
            raise DataError(str(folder / "models.npz"), f"has no action matched to {requested!r}",
                            "actions here: " + ", ".join(f"{a} ({models.action_labels.get(a, '?')})"
                                                         for a in usable))
        return int(named[0])
    if requested is not None:
        if requested not in usable:
            raise DataError(str(folder / "models.npz"), f"has no action {requested} with a phase model",
                            "actions here: " + ", ".join(map(str, usable)))
        return int(requested)
    walk = [a for a, name in models.action_labels.items() if name == "walk" and a in usable]
    if walk:
        return walk[0]
    if not usable:
        raise DataError(str(folder / "models.npz"), "no action with a phase model")
    length = {a: sum(sg.end - sg.start for sg in models.segments if sg.action == a) for a in usable}
    return max(usable, key=lambda a: length[a])


def command_pipeline(rec, models, Z: np.ndarray, action: int, replay: ActionReplay | None = None,
                     decoder_iters: int = 0):
    """The pipeline with a command decoder fitted on the action's frames of the recording ``rec``
    (:func:`hoapexp.regen.replay.action.command_decoder`), or the pipeline itself (with a warning) when the
    recording has no commands or is not the one segmented. With a re-timed ``replay`` (its ``frames``
    set): the decoder fitted on its curve's points and the commands of those frames
    (:func:`hoapexp.regen.replay.retime.curve_decoder`, ``decoder_iters`` L-BFGS iterations)."""
    if rec.q_cmd is None or rec.n_samples != len(Z):
        why = "has no q_cmd" if rec.q_cmd is None else "is not the segmented one"
        log.warning("regen: no command decoder (the recording %s); replaying measured angles", why)
        return models.pipeline
    cols = [rec.joint_names.index(c) for c in models.pipeline.channels]
    if replay is not None and replay.frames is not None:
        zc = replay.curve.z(replay.theta_data)
        q_cmd = rec.q_cmd[replay.frames][:, cols]
        pipe = curve_decoder(models.pipeline, zc, q_cmd, decoder_iters)
        err = float(np.sqrt(np.mean((pipe.decode(zc) - q_cmd) ** 2)))
        log.info("regen: decoder fitted on the re-timed curve (%d steady frames), command RMS error %.4f rad",
                 len(zc), err)
        return pipe
    fr = np.concatenate([np.arange(sg.start, sg.end) for sg in models.segments if sg.action == action])
    q, q_cmd = rec.q[fr][:, cols], rec.q_cmd[fr][:, cols]
    pipe = command_decoder(models.pipeline, q, q_cmd)
    err = float(np.sqrt(np.mean((pipe.decode(models.pipeline.encode(q)) - q_cmd) ** 2)))
    log.info("regen: command decoder fitted on %d frames, command RMS error %.4f rad", len(fr), err)
    return pipe


def build_replay(models, Z: np.ndarray, action: int, sim, pipeline=None, retime=None, seed: int = 0
                 ) -> ActionReplay:
    """The :class:`~hoapexp.regen.replay.action.ActionReplay` of ``action`` on ``sim``'s robot; ``retime``:
    the :class:`~hoapexp.regen.study.settings.Retime` settings (None or not enabled: the CNLPCA curve as it
    is); ``seed``: the re-timed curve's fit seed (the run's)."""
    r = sim.robot
    names = list(r.spec.joints)
    jr = np.array([r.mj_model.jnt_range[r.mj_model.joint(n).id] for n in names])
    rt = None
    if retime is not None and retime.enabled:
        rt = {"margin_s": retime.margin_s, "hidden": retime.hidden, "period_tol": retime.period_tol,
              "seed": int(seed)}
    return make_replay(pipeline or models.pipeline, models.actions[action], Z, models.segments, action,
                       models.rate_hz, names, r.joint_vector(r.home_qpos()), jr[:, 0], jr[:, 1], retime=rt)


def load_action(folder: Path, requested: int | None, sim, retime, seed: int, decoder: bool,
                recording: Callable[[], object], start: str = "home", control_dt: float = 0.01):
    """The chosen action of a segmentation ``folder`` (models.npz, latent.npz) and its replay on ``sim``
    (re-timed as ``retime`` says; with the command decoder fitted on ``recording()`` where ``decoder``;
    ``start="recorded"``: setting off as ``recording()`` did, at ``control_dt`` s a command,
    :func:`~hoapexp.regen.replay.action.recorded_start`) -> (models, action, replay)."""
    from hoapexp.models_io import load_models

    models = load_models(folder / "models.npz")
    Z = np.asarray(np.load(folder / "latent.npz")["Z"], float)
    action = choose_action(models, requested, folder)
    replay = build_replay(models, Z, action, sim, models.pipeline, retime, seed)
    if decoder:
        pipe = command_pipeline(recording(), models, Z, action, replay, int(retime.decoder_iters))
        replay = dataclasses.replace(replay, pipeline=pipe)
    if start == "recorded":
        replay = recorded_start(replay, recording(), models.segments, action, control_dt)
    return models, action, replay
