"""task=regen: replay the walk of a segmentation run, learn F, optimise the phase (and the latent point).

Outputs in the run folder: ``runs/*.npz`` (each executed run: the Recording keys plus qpos, qvel, theta,
z, solve times; :class:`hoapexp.regen.control.execute.Run`), ``metrics.json`` (the baseline and every
iteration of each optimiser, the faster gaits, the dynamics check), the figures, and ``segmentation/`` when
the segmentation ran inline. The study itself is :class:`hoapexp.regen.study.walk_opt.WalkStudy`.
"""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from hoapexp.cache import run_log
from hoapexp.components import instantiate_checked
from hoapexp.errors import ConfigError, DataError
from hoapexp.io import versions, write_json

log = logging.getLogger("hoapexp")


def check_regen(cfg: DictConfig):
    """Every check of a regen run that needs no files (the precheck runs it before Hydra makes the run
    folder): the ``regen`` settings, each optimiser and its cost terms as they will be built, F for both
    inputs -> (settings, optimiser specs by kind)."""
    from hoapexp.data.soccer import GAIT_ROBOTS
    from hoapexp.regen.study.plan import check_specs
    from hoapexp.regen.study.settings import settings

    robot = cfg.robot.get("name")
    if robot not in GAIT_ROBOTS:  # the replayed action comes from the robot's own soccer session
        raise ConfigError("robot", robot, "a robot the soccer session's gait walks: "
                          + ", ".join(GAIT_ROBOTS))
    s = settings(cfg)
    stab = instantiate_checked("stabiliser", cfg.stabiliser)
    if s.stabilise_optimisers and not getattr(stab, "active", False):
        raise ConfigError("regen.stabilise_optimisers", True, "false, or a stabiliser to carry "
                          "(stabiliser=gyro_feedback)")
    return s, check_specs(cfg, s)


def _segmentation(cfg: DictConfig, run, out: Path) -> Path:
    if run is None:
        from hoapexp.tasks.segment import run_segment

        seg_out = out / "segmentation"
        seg_out.mkdir(parents=True, exist_ok=True)
        log.info("regen: segmenting the recording inline into %s", seg_out)
        run_segment(cfg, seg_out)
        return seg_out
    folder = Path(str(run))
    if not (folder / "models.npz").is_file():
        raise DataError(str(folder), "no models.npz here", "give regen.segmentation_run the folder of a "
                        "segmentation run (task=segment), or null to segment inline")
    if not (folder / "latent.npz").is_file():
        raise DataError(str(folder), "no latent.npz here (the action's phase rate is measured on it)",
                        "rerun the segmentation with this version")
    return folder


def action_replay(cfg: DictConfig, s, folder: Path):
    """The chosen action of a segmentation ``folder``, its simulator and its replay (a stage of the cache,
    ``walk_replay``: the re-timed curve's fit and the command decoder's) -> (models, action, sim, replay,
    the replay's key)."""
    from hoapexp.cache import stage
    from hoapexp.regen.replay.build import load_action
    from hoapexp.sim.simulator import Simulator
    from hoapexp.tasks.data import load_recording

    sim = Simulator(cfg.robot.name if "name" in cfg.robot else "hoap2")
    rec = load_recording(cfg) if s.command_decoder or s.start == "recorded" else None
    key = replay_key(cfg, s, folder, sim, rec)

    def compute():
        return load_action(folder, s.action, sim, s.retime, int(cfg.seed), s.command_decoder, lambda: rec,
                           s.start, s.control_dt)

    models, action, replay = stage("walk_replay", key, compute, cfg.get("cache_dir"))
    return models, action, sim, replay, key


def replay_key(cfg: DictConfig, s, folder: Path, sim, rec) -> str:
    """The replay's key: the segmentation's files, the recording the decoder is fitted on, the replay's
    settings, the robot's files, the code and the versions it depends on."""
    import dataclasses

    import mujoco
    import numpy as np
    import torch

    from hoapexp.cache import code_hash, files_key, key_of, recording_key

    spec = sim.robot.spec
    return key_of("walk_replay", files_key(folder / "models.npz", folder / "latent.npz"),
                  None if rec is None else recording_key(rec), s.action, dataclasses.asdict(s.retime),
                  int(cfg.seed), s.command_decoder, s.start, s.control_dt,
                  files_key(spec.model_file, spec.scene_file),
                  code_hash("hoapexp.regen.replay", "hoapexp.models_io", "hoapexp.robot", "hoapexp.sim"),
                  mujoco.__version__, torch.__version__, np.__version__)


def run_regen(cfg: DictConfig, out: Path) -> dict:
    import time

    from hoapexp.progress import bars_shown
    from hoapexp.regen.study.settings import learning_seed
    from hoapexp.regen.study.walk_opt import WalkStudy

    t0, c0 = time.perf_counter(), time.process_time()
    # every component is built (and its config checked) before the heavy work
    s, specs = check_regen(cfg)
    if s.segmentation_run is not None:
        _segmentation(cfg, s.segmentation_run, out)  # checks the folder before anything heavy
    folder = _segmentation(cfg, s.segmentation_run, out)
    models, action, sim, replay, key = action_replay(cfg, s, folder)
    lead = 0 if replay.lead_in is None else len(replay.lead_in)
    log.info("regen: action %d (%s), phase rate %.3f rad/s, start phase %.3f%s", action,
             models.action_labels.get(action, "unlabelled"), replay.phase_rate, replay.theta0,
             f", after the recorded setting-off ({lead * s.control_dt:.2f} s)" if lead else "")

    seed = learning_seed(s, int(cfg.seed))
    own = {} if cfg.sensorimotor.get("seed") is not None else {"seed": seed}

    def make_model(inp: str):
        return instantiate_checked("sensorimotor", cfg.sensorimotor, input=inp, **own)

    from hoapexp.gait.body import Body

    stabiliser = instantiate_checked("stabiliser", cfg.stabiliser).bind(replay.joint_names,
                                                                        Body(sim.robot).role_joints())

    def ceiling() -> dict:
        from hoapexp.gait.ceiling import cached_ceiling

        data = cfg.get("data") or {}
        return cached_ceiling(sim.robot.spec.name, s.max_joint_speed,
                              float(data.get("double_support_ratio", 0.3)), float(data.get("knee_bend", 1.0)),
                              cfg.get("cache_dir"), bars_shown(cfg.progress))

    # the walks' bars only on a terminal; elsewhere each run is one log line of its stage (hoapexp.progress)
    study = WalkStudy(sim, replay, s, specs, make_model, out, seed, bars_shown(cfg.progress),
                      bool(cfg.get("figures", True)), replay_key=key, cache_dir=cfg.get("cache_dir"),
                      stabiliser=stabiliser, ceiling=ceiling)
    metrics = study.run()
    metrics["action"] = {
        "id": action,
        "label": models.action_labels.get(action),
        "segmentation": str(folder),
        "phase_rate_rad_s": replay.phase_rate,
        "theta0": replay.theta0,
        # how each run sets off (regen.start) and the recorded setting-off's length (control steps)
        "start": s.start,
        "lead_in_steps": lead,
        "retimed": replay.frames is not None,
        # the seed of the re-timed curve's fit (the run's): the baseline walk depends on it
        "retime_seed": None if replay.frames is None else int(cfg.seed),
        "learning_seed": seed,
        "n_steady_frames": None if replay.frames is None else int(len(replay.frames)),
    }
    # by kind; "phase@speedup", "latent3d@speedup": the optimisers at the faster gaits (regen.speedup.phase,
    # regen.speedup.latent3d), with the 1x eps_theta (each gait's own is in speedups)
    metrics["optimiser_config"] = {k: OmegaConf.to_container(v.node, resolve=True) for k, v in specs.items()}
    metrics["cost"] = {k: v.terms for k, v in specs.items()}
    metrics["versions"] = versions()
    metrics["stages"] = run_log()
    metrics["seconds"] = time.perf_counter() - t0
    metrics["cpu_seconds"] = time.process_time() - c0
    write_json(out / "metrics.json", metrics)
    return metrics
