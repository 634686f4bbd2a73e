"""task=regen: replay the walk of a segmentation run, learn F, optimise the phase (and the latent point).

Outputs in the run folder: ``runs/*.npz`` (each executed run: the Recording keys plus qpos, qvel, theta,
z, solve times; :class:`hoapexp.regen.execute.Run`), ``metrics.json`` (the baseline and every iteration of
each optimiser, the faster gaits, the dynamics check), the figures, and ``segmentation/`` when the
segmentation ran inline.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from hoapexp.cache import run_log
from hoapexp.components import instantiate_checked
from hoapexp.errors import ConfigError, DataError, is_number
from hoapexp.io import versions, write_json
from hoapexp.paths import CONF_DIR

log = logging.getLogger("hoapexp")


def _regen_defaults() -> dict:
    """The ``regen:`` block of the package's ``config.yaml``: the keys and defaults a run may override."""
    node = OmegaConf.load(CONF_DIR / "config.yaml").get("regen")
    return OmegaConf.to_container(node, resolve=True)


REGEN_DEFAULTS = _regen_defaults()
_TARGETS = {
    "phase": "hoapexp.regen.optim_phase.PhaseOptimiser",
    "latent3d": "hoapexp.regen.optim_latent.Latent3DOptimiser",
}


def regen_settings(cfg: DictConfig) -> dict:
    """``cfg.regen`` over the defaults, checked (ConfigError naming the key)."""
    node = cfg.get("regen") or {}
    s = dict(REGEN_DEFAULTS)
    given = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
    unknown = sorted(set(given) - set(REGEN_DEFAULTS))
    if unknown:
        raise ConfigError(f"regen.{unknown[0]}", given[unknown[0]], "keys: " + ", ".join(REGEN_DEFAULTS))
    s.update(given)
    opts = list(s["optimisers"] or [])
    bad = [o for o in opts if o not in _TARGETS]
    if bad:
        raise ConfigError("regen.optimisers", bad[0], "a list of: " + ", ".join(_TARGETS))
    s["optimisers"] = opts
    if not all(isinstance(k, int | float) and k > 0 for k in s["speedups"] or []):
        raise ConfigError("regen.speedups", s["speedups"], "a list of positive factors")
    if s["action"] is not None and not (isinstance(s["action"], int) and s["action"] >= 0):
        raise ConfigError("regen.action", s["action"], "null (the walk) or an action id >= 0")
    rt = dict(REGEN_DEFAULTS["retime"])
    bad_rt = sorted(set(s["retime"] or {}) - set(rt))
    if bad_rt:
        raise ConfigError(f"regen.retime.{bad_rt[0]}", s["retime"][bad_rt[0]], "keys: " + ", ".join(rt))
    rt.update(s["retime"] or {})
    s["retime"] = rt
    iters = rt["decoder_iters"]
    if not (isinstance(rt["hidden"], int) and rt["hidden"] >= 2 and rt["margin_s"] >= 0
            and 0 < rt["period_tol"] < 1 and isinstance(iters, int) and iters >= 0):
        raise ConfigError("regen.retime", rt, "hidden an integer >= 2, margin_s >= 0, period_tol in (0, 1), "
                          "decoder_iters an integer >= 0")
    if rt["seed"] is not None and not (isinstance(rt["seed"], int) and not isinstance(rt["seed"], bool)
                                       and rt["seed"] >= 0):
        raise ConfigError("regen.retime.seed", rt["seed"], "null (the run's seed) or an integer >= 0")
    if not (isinstance(s["phase_floor"], int | float) and s["phase_floor"] >= 0):
        raise ConfigError("regen.phase_floor", s["phase_floor"], "a fraction >= 0 of the action's phase step")
    si = s.get("speedup_iterations")
    if not (isinstance(si, int) and not isinstance(si, bool) and si >= 1):
        raise ConfigError("regen.speedup_iterations", si, "an integer >= 1")
    slc = s.get("speedup_lag_cost")
    if slc is not None and not (is_number(slc) and slc >= 0):
        raise ConfigError("regen.speedup_lag_cost", slc, "null (regen.lag_cost) or a number >= 0")
    ee = s.get("explore_eps_theta")
    if ee is not None and not (is_number(ee) and 0 < ee < 2 * np.pi):
        raise ConfigError("regen.explore_eps_theta", ee, "null (the largest eps_theta of regen.optimisers) "
                          "or a number in the open interval (0, 2 pi)")
    sf = s.get("speedup_floor")
    if sf is not None and not (is_number(sf) and 0 <= sf <= s["phase_floor"]):
        raise ConfigError("regen.speedup_floor", sf, f"null or a fraction in [0, regen.phase_floor = "
                          f"{s['phase_floor']}] of the faster phase step")
    return s


def optimiser_node(cfg: DictConfig, kind: str, eps_default: float | None, extra: dict | None = None
                   ) -> DictConfig:
    """The optimiser's config: ``cfg.optimiser`` when it is this kind (command-line overrides apply),
    else ``hoapexp/conf/optimiser/<kind>.yaml`` with eps_theta taken from ``eps_default`` (when given) and the
    keys of ``extra`` (``regen.latent`` for latent3d) set."""
    if str(cfg.optimiser.get("_target_")) == _TARGETS[kind]:
        return cfg.optimiser
    root = OmegaConf.create({"seed": cfg.seed, "progress": cfg.progress})
    root.node = OmegaConf.load(CONF_DIR / "optimiser" / f"{kind}.yaml")
    if eps_default is not None:
        root.node.eps_theta = float(eps_default)
    return _with(root.node, extra, "regen.latent", kind)


SPEEDUP_KEY = {"phase": "speedup_phase", "latent3d": "speedup_latent"}


def _user_error(exc: ConfigError, cfg: DictConfig, s: dict, kind: str, fast: bool) -> ConfigError:
    """``exc`` about optimiser setting ``optimiser.K`` renamed to the key the user set it with: the faster
    gaits' ``regen.speedup_phase.K`` / ``regen.speedup_latent.K``, or for latent3d built beside the selected
    optimiser group ``regen.latent.K`` (``regen.latent_eps_theta`` for its eps); else unchanged."""
    if not exc.key.startswith("optimiser."):
        return exc
    sub = exc.key.split(".", 1)[1]
    key = exc.key
    in_group = str(cfg.optimiser.get("_target_")) == _TARGETS[kind]
    if fast and sub in (s.get(SPEEDUP_KEY[kind]) or {}):
        key = f"regen.{SPEEDUP_KEY[kind]}.{sub}"
    elif kind == "latent3d" and not in_group and sub in (s["latent"] or {}):
        key = f"regen.latent.{sub}"
    elif kind == "latent3d" and sub == "eps_theta" and s["latent_eps_theta"] is not None:
        key = "regen.latent_eps_theta"
    return ConfigError(key, exc.value, exc.allowed)


def _with(node: DictConfig, extra: dict | None, key: str, kind: str) -> DictConfig:
    """A copy of an optimiser ``node`` with the keys of ``extra`` set (each a key of the optimiser's config;
    ``key`` names the regen setting in the error)."""
    node = OmegaConf.create(OmegaConf.to_container(node, resolve=True))
    for k, v in (extra or {}).items():
        if k not in node or str(k).startswith("_"):
            raise ConfigError(f"{key}.{k}", v, f"keys of conf/optimiser/{kind}.yaml: "
                              + ", ".join(str(x) for x in node if not str(x).startswith("_")))
        node[k] = v
    return node


def _segmentation(cfg: DictConfig, s: dict, out: Path) -> Path:
    run = s["segmentation_run"]
    if run is None:
        from hoapexp.tasks.segment import run_segment

        seg_out = out / "segmentation"
        seg_out.mkdir(parents=True, exist_ok=True)
        log.info("regen: segmenting the recording inline into %s", seg_out)
        run_segment(cfg, seg_out)
        return seg_out
    folder = Path(str(run))
    if not (folder / "models.npz").is_file():
        raise DataError(
            str(folder),
            "no models.npz here",
            "give regen.segmentation_run the folder of a "
            "segmentation run (task=segment), or null to segment inline",
        )
    if not (folder / "latent.npz").is_file():
        raise DataError(
            str(folder),
            "no latent.npz here (the action's phase rate is measured on it)",
            "rerun the segmentation with this version",
        )
    return folder


def choose_action(models, requested: int | None, folder: Path) -> int:
    """The requested action, else the one matched to "walk", else the one with the most frames."""
    present = sorted({sg.action for sg in models.segments})
    usable = [a for a in present if a < len(models.actions) and models.actions[a] is not None]
    if requested is not None:
        if requested not in usable:
            raise DataError(
                str(folder / "models.npz"),
                f"has no action {requested} with a phase model",
                "actions here: " + ", ".join(map(str, usable)),
            )
        return int(requested)
    walk = [a for a, name in models.action_labels.items() if name == "walk" and a in usable]
    if walk:
        return walk[0]
    if not usable:
        raise DataError(str(folder / "models.npz"), "no action with a phase model")
    length = {a: sum(sg.end - sg.start for sg in models.segments if sg.action == a) for a in usable}
    return max(usable, key=lambda a: length[a])


def command_pipeline(cfg: DictConfig, models, Z: np.ndarray, action: int, replay=None,
                     decoder_iters: int = 0):
    """The pipeline with a command decoder fitted on the action's frames of the recording (see
    :func:`hoapexp.regen.replay.command_decoder`), or the pipeline itself (with a warning) when the
    recording has no commands or is not the one segmented. With a re-timed ``replay`` (its ``frames``
    set): the decoder fitted on its curve's points and the commands of those frames
    (:func:`hoapexp.regen.retime.curve_decoder`, ``decoder_iters`` L-BFGS iterations)."""
    from hoapexp.regen.replay import command_decoder
    from hoapexp.regen.retime import curve_decoder
    from hoapexp.tasks.data import load_recording

    rec = load_recording(cfg)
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


def retime_seed(retime: dict, seed: int) -> int:
    """The re-timed curve's fit seed: ``retime["seed"]`` (regen.retime.seed) if set, else the run's
    ``seed``."""
    return int(seed if retime.get("seed") is None else retime["seed"])


def build_replay(models, Z: np.ndarray, action: int, sim, pipeline=None, retime: dict | None = None,
                 seed: int = 0):
    """The :class:`~hoapexp.regen.replay.ActionReplay` of ``action`` on ``sim``'s robot; ``retime``: the
    ``regen.retime`` settings (None or enabled false: the CNLPCA curve as it is); ``seed``: the re-timed
    curve's fit seed, unless ``retime["seed"]`` is set (regen.retime.seed)."""
    from hoapexp.regen.replay import make_replay

    r = sim.robot
    names = list(r.spec.joints)
    jr = np.array([r.mj_model.jnt_range[r.mj_model.joint(n).id] for n in names])
    rt = None
    if retime and retime.get("enabled", True):
        rt = {k: v for k, v in retime.items() if k not in ("enabled", "decoder_iters", "seed")}
        rt["seed"] = retime_seed(retime, seed)
    return make_replay(pipeline or models.pipeline, models.actions[action], Z, models.segments, action,
                       models.rate_hz, names, r.joint_vector(r.home_qpos()), jr[:, 0], jr[:, 1], retime=rt)


def action_replay(cfg: DictConfig, s: dict, folder: Path):
    """The chosen action of a segmentation ``folder`` (models.npz, latent.npz), its simulator and its
    :class:`~hoapexp.regen.replay.ActionReplay` (re-timed, with the command decoder, as ``s`` says)
    -> (models, action, sim, replay)."""
    from hoapexp.models_io import load_models
    from hoapexp.sim.simulator import Simulator

    models = load_models(folder / "models.npz")
    Z = np.asarray(np.load(folder / "latent.npz")["Z"], float)
    action = choose_action(models, s["action"], folder)
    sim = Simulator(cfg.robot.name if "name" in cfg.robot else "hoap2")
    replay = build_replay(models, Z, action, sim, models.pipeline, s["retime"], int(cfg.seed))
    if s["command_decoder"]:
        pipe = command_pipeline(cfg, models, Z, action, replay, int(s["retime"]["decoder_iters"]))
        replay = dataclasses.replace(replay, pipeline=pipe)
    return models, action, sim, replay


def loop_settings(cfg: DictConfig, s: dict):
    """The learning loop's settings from the checked ``regen`` block ``s`` (ConfigError on a bad value)."""
    from hoapexp.regen.loop import LoopSettings

    return LoopSettings(
        duration_s=float(s["duration_s"]),
        iterations=s["iterations"],
        exploration_runs=s["exploration_runs"],
        explore_duration_s=s["explore_duration_s"],
        control_dt=float(s["control_dt"]),
        blend_s=float(s["blend_s"]),
        seed=int(cfg.seed),
        check_every=int(s["check_every"]),
        progress=bool(cfg.progress),
        rate_cost=float(s["rate_cost"]),
        explore_hold_steps=s["explore_hold_steps"],
        lag_cost=s["lag_cost"],
        lag_steps=s["lag_steps"],
        lag_integral_steps=s.get("lag_integral_steps", 0.0),
        latent_lag_cost=s["latent_lag_cost"],
        rate_change_cost=s.get("rate_change_cost", 0.0),
        latent_explore_runs=s.get("latent_explore_runs", 0),
        latent_explore_hold_steps=s.get("latent_explore_hold_steps"),
    )


def check_regen(cfg: DictConfig) -> tuple[dict, dict, object]:
    """Every check of a regen run that needs no files (the precheck runs it before Hydra makes the run
    folder): the ``regen`` block, each optimiser as it will be built, F for both inputs, the loop's
    settings -> (regen settings, optimiser nodes by kind, LoopSettings)."""
    from hoapexp.regen.nlp_options import check_lambdas_fit

    s = regen_settings(cfg)
    opt_nodes = {}
    eps = float(cfg.optimiser.eps_theta) if "eps_theta" in cfg.optimiser else None

    def checked(node, kind: str, fast: bool):
        """instantiate_checked, a bad value named by the key the user gave (regen.speedup_latent.horizon,
        regen.latent.tube_radius, regen.latent_eps_theta), not by the optimiser's own (optimiser.horizon)."""
        try:
            instantiate_checked("optimiser", node)
        except ConfigError as exc:
            raise _user_error(exc, cfg, s, kind, fast) from None

    for kind in s["optimisers"]:
        e = s["latent_eps_theta"] if kind == "latent3d" and s["latent_eps_theta"] is not None else eps
        node = optimiser_node(cfg, kind, e, s["latent"] if kind == "latent3d" else None)
        checked(node, kind, False)
        opt_nodes[kind] = node
        # the faster gaits' optimiser, checked as it will be built
        key = SPEEDUP_KEY[kind]
        fast = s.get(key, {})
        if s["speedups"] and not isinstance(fast, dict):
            raise ConfigError(f"regen.{key}", fast, f"a mapping of {kind} optimiser settings, e.g. "
                              "{horizon: 30, rollout_rate: held}")
        if s["speedups"]:
            opt_nodes[f"{kind}@speedup"] = _with(node, fast, f"regen.{key}", kind)
            checked(opt_nodes[f"{kind}@speedup"], kind, True)
    for inp in ("theta", "z"):
        model = instantiate_checked("sensorimotor", cfg.sensorimotor, input=inp)
    change = s.get("rate_change_cost", 0.0)
    if "phase" in s["optimisers"] and is_number(change) and change > 0 and int(model.order) < 3:
        raise ConfigError("regen.rate_change_cost", change, "0, or an F of order >= 3 (sensorimotor.order "
                          f"is {model.order}): the cost reads the last two phase steps")
    # each optimiser's weights against the state F predicts (setup checks it too, but after the heavy work)
    ns, sensors = int(getattr(model, "state_dim", 3)), tuple(getattr(model, "sensors", ("gyro",)))
    for name, node in opt_nodes.items():
        kind, _, fast = name.partition("@")
        try:
            check_lambdas_fit(list(node.lambdas), ns, sensors)
        except ConfigError as exc:
            raise _user_error(exc, cfg, s, kind, bool(fast)) from None
    return s, opt_nodes, loop_settings(cfg, s)


def run_regen(cfg: DictConfig, out: Path) -> dict:
    from hoapexp.regen.walk_opt import regenerate

    # every component is built (and its config checked) before the heavy work
    s, opt_nodes, settings = check_regen(cfg)
    sm = cfg.sensorimotor
    if s["segmentation_run"] is not None:
        _segmentation(cfg, s, out)  # checks the folder before the segmentation or anything heavy
    folder = _segmentation(cfg, s, out)
    models, action, sim, replay = action_replay(cfg, s, folder)
    log.info(
        "regen: action %d (%s), phase rate %.3f rad/s, start phase %.3f",
        action,
        models.action_labels.get(action, "unlabelled"),
        replay.phase_rate,
        replay.theta0,
    )

    def make_model(inp: str):
        return instantiate_checked("sensorimotor", sm, input=inp)

    def make_opt(kind: str, eps_scale: float = 1.0, speedup: bool = False):
        node = opt_nodes.get(f"{kind}@speedup", opt_nodes[kind]) if speedup else opt_nodes[kind]
        extra = {} if eps_scale == 1.0 else {"eps_theta": float(node.eps_theta) * eps_scale}
        return lambda: instantiate_checked("optimiser", node, **extra)

    metrics = regenerate(sim, replay, settings, s, make_model, make_opt, out)
    metrics["action"] = {
        "id": action,
        "label": models.action_labels.get(action),
        "segmentation": str(folder),
        "phase_rate_rad_s": replay.phase_rate,
        "theta0": replay.theta0,
        "retimed": replay.frames is not None,
        # the seed of the re-timed curve's fit: the baseline walk depends on it (regen.retime.seed)
        "retime_seed": None if replay.frames is None else retime_seed(s["retime"], int(cfg.seed)),
        "n_steady_frames": None if replay.frames is None else int(len(replay.frames)),
    }
    # by kind; "phase@speedup", "latent3d@speedup": the optimisers at the faster gaits (regen.speedup_phase,
    # regen.speedup_latent)
    metrics["optimiser_config"] = {k: OmegaConf.to_container(v, resolve=True) for k, v in opt_nodes.items()}
    metrics["versions"] = versions()
    metrics["stages"] = run_log()
    write_json(out / "metrics.json", metrics)
    return metrics
