"""The learning loop (paper 1 section 5): explore, fit F, run the optimised controller, add, refit.

Iteration 0 records exploration replays whose phase advances by seeded random steps in the interval, so
that F sees varied actions (the plain replay, the baseline, is added too). Each iteration i = 1..n fits F on
every run so far (its walking part, up to a fall), reports F's one-step error on the run it then drives
(held out: not yet in the training data), runs the optimised controller in MuJoCo and adds the run. F's
input is theta for the phase optimiser and z for latent3d.

Every value is explicit: a :class:`Gait` holds the nominal phase step and the interval's floor of one
speed, an :class:`OptimiserSpec` the optimiser's settings (its eps_theta the interval's width at that gait)
and its cost terms.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi
import numpy as np
from omegaconf import OmegaConf

from hoapexp.components import check_component, instantiate_checked
from hoapexp.errors import DataError
from hoapexp.regen.control.execute import Run, run_policy
from hoapexp.regen.control.explore import ConstantRate, RandomLatent, RandomRate, RandomReach
from hoapexp.regen.control.optimised import LatentPolicy, PhasePolicy, ShiftedPhaseModel, check_summary
from hoapexp.regen.model.sensors import recording_state
from hoapexp.regen.replay.action import ActionReplay
from hoapexp.regen.replay.limits import reacher
from hoapexp.regen.study.metrics import walking_window
from hoapexp.regen.study.settings import Regen

log = logging.getLogger("hoapexp")

INPUT_OF = {"phase": "theta", "latent3d": "z"}


@dataclass(frozen=True)
class Gait:
    """One speed of the action: ``speed`` x its own phase rate, ``step`` the nominal phase step per control
    step (rad), ``floor`` the phase interval's lower end above theta_{t-1} (rad), ``duration_s`` of each
    optimised run's walk, ``schedule`` the phase step of the schedule a lag term pulls towards (``step``,
    or at a faster gait the step of the fastest replay the joint speed limit lets the robot follow)."""

    speed: float
    step: float
    floor: float
    duration_s: float
    schedule: float


@dataclass(frozen=True)
class OptimiserSpec:
    """How to build one optimiser at one gait: ``kind``, ``node`` its settings (``eps_theta``: the
    interval's width), ``terms`` its cost terms by name (configs with ``_target_``), ``key`` the config path
    its settings came from and ``cost_key`` that of its terms (errors name them)."""

    kind: str
    node: object
    terms: dict
    key: str = "optimiser"
    cost_key: str = "regen.cost"

    @property
    def eps_theta(self) -> float:
        return float(self.node.eps_theta)

    def build_terms(self) -> list:
        return [check_component(f"{self.cost_key}.{self.kind}.{name}", OmegaConf.create(conf))
                for name, conf in self.terms.items() if conf is not None]

    def build(self):
        """A fresh optimiser (not yet set up) with its terms."""
        return instantiate_checked(self.key, self.node, terms=self.build_terms())


def training_pairs(
    runs: list[Run], input: str, sensors: tuple[str, ...] = ("gyro",)
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each run's walking part as (sensory state (T, ns), theta (T,) or z (T, 3)) for ``TimeDelayRBF.fit``
    (the state of :func:`hoapexp.regen.model.sensors.recording_state`; the gyro (T, 3) by default)."""
    out = []
    for r in runs:
        idx = walking_window(r)
        if len(idx) < 4:
            continue
        u = r.extras["theta"][idx] if input == "theta" else r.extras["z"][idx]
        angmom = r.extras.get("angmom")
        if "angmom" in sensors and angmom is None:
            raise DataError(r.name, "has no angular momentum (extras['angmom']), which the sensors' angmom "
                            "channel needs", "record it again with this version (run_policy records it)")
        out.append((recording_state(r.recording, sensors, angmom)[idx], u))
    return out


def execute(sim, replay: ActionReplay, policy, name: str, s: Regen, duration_s: float, progress: bool,
            stabiliser=None) -> Run:
    return run_policy(sim, replay, policy, duration_s, name, control_dt=s.control_dt, blend_s=s.blend_s,
                      max_joint_speed=s.max_joint_speed, progress=progress, stabiliser=stabiliser)


def baseline_run(sim, replay: ActionReplay, s: Regen, gait: Gait, name: str = "baseline",
                 progress: bool = False, stabiliser=None) -> Run:
    """The plain replay at the gait's nominal step (with ``stabiliser``: the stabilised replay)."""
    return execute(sim, replay, ConstantRate(gait.step), name, s, gait.duration_s, progress, stabiliser)


def explore_run(sim, replay: ActionReplay, s: Regen, gait: Gait, eps_theta: float, hold: int, seed: int,
                name: str, progress: bool = False, stabiliser=None) -> Run:
    """One replay with random phase steps in (floor, floor + eps_theta], each held ``hold`` control steps."""
    policy = RandomRate(eps_theta + gait.floor, seed, low=gait.floor, hold=hold)
    return execute(sim, replay, policy, name, s, s.explore.duration_s or gait.duration_s, progress,
                   stabiliser)


def latent_explore_run(sim, replay: ActionReplay, s: Regen, gait: Gait, eps_theta: float, radius: float,
                       seed: int, name: str, progress: bool = False, stabiliser=None) -> Run:
    """One replay with random phase steps in (floor, floor + eps_theta] and random offsets from the curve of
    at most ``radius`` (the latent optimiser's tube), each latent point's decoded joints inside their
    limits."""
    lo, hi = replay.channel_limits()

    def feasible(z: np.ndarray) -> bool:
        q = replay.pipeline.decode(np.asarray(z, float)[None])[0]
        return bool(np.all(q >= lo) and np.all(q <= hi))

    policy = RandomLatent(eps_theta + gait.floor, seed, radius, replay.z_of_theta, feasible, low=gait.floor,
                          hold=s.explore.hold_steps)
    return execute(sim, replay, policy, name, s, s.explore.duration_s or gait.duration_s, progress,
                   stabiliser)


def reach_explore_run(sim, replay: ActionReplay, s: Regen, gait: Gait, eps_theta: float, radius: float,
                      seed: int, name: str, progress: bool = False, stabiliser=None) -> Run:
    """One replay of a faster gait with random phase steps in (floor, floor + eps_theta] and random target
    offsets of at most ``radius`` from the curve (held ``latent_hold_steps``), each point sent the one
    towards its target that the joint speed limit lets the robot reach in a control step
    (:class:`~hoapexp.regen.control.explore.RandomReach`)."""
    policy = RandomReach(eps_theta + gait.floor, seed, radius, replay.z_of_theta,
                         reacher(replay, joint_step(s)), low=gait.floor, hold=s.explore.hold_of("latent3d"))
    return execute(sim, replay, policy, name, s, s.explore.duration_s or gait.duration_s, progress,
                   stabiliser)


def joint_step(s: Regen) -> float:
    """The largest change of a joint target in one control step: the joint speed limit times the step."""
    return float(s.max_joint_speed) * float(s.control_dt)


def replay_joints(replay: ActionReplay):
    """theta (1, N) CasADi row -> (J, N) the action's decoded joint targets on its curve (the channels)."""
    from hoapexp.regen.model.nlpca import curve_casadi, mlp_casadi

    p = replay.pipeline

    def joints(theta):
        n = theta.shape[1]
        c = curve_casadi(replay.curve_layers(), theta)
        if replay.offset is not None:
            c = c + replay.offset.casadi(theta)
        q = mlp_casadi(replay.decoder_layers(), c)
        return q * casadi.repmat(casadi.DM(p.std), 1, n) + casadi.repmat(casadi.DM(p.mean), 1, n)

    return joints


def make_policy(kind: str, optimiser, model, replay: ActionReplay, gait: Gait, check_every: int,
                step: float | None = None):
    """Set ``optimiser`` up on the fitted F ``model`` at ``gait`` and wrap it as a policy whose phase
    interval is (theta_{t-1} + floor, theta_{t-1} + floor + eps_theta]; ``step``: the largest change of
    a decoded joint per control step the optimiser may send (None: no such constraint)."""
    if kind == "phase":
        optimiser.setup(ShiftedPhaseModel(model, gait.floor), rollout_step=gait.step,
                        history_shift=gait.floor, joints=None if step is None else replay_joints(replay),
                        joint_step=step)
        return PhasePolicy(optimiser, check_every, gait.floor, reference_step=gait.schedule)
    lo, hi = replay.channel_limits()
    p = replay.pipeline
    optimiser.setup(model, replay.curve_layers(), replay.decoder_layers(), p.mean, p.std, lo, hi,
                    rollout_step=gait.step, history_shift=gait.floor, joint_step=step,
                    curve_offset=replay.offset)
    return LatentPolicy(optimiser, replay.z_of_theta, check_every, gait.floor, reference_step=gait.schedule)


def learning_loop(
    sim,
    replay: ActionReplay,
    spec: OptimiserSpec,
    gait: Gait,
    make_model: Callable[[str], object],
    data: list[Run],
    s: Regen,
    iterations: int,
    prefix: str,
    on_run: Callable[[Run], None] | None = None,
    progress: bool = False,
    stabiliser=None,
) -> list[dict]:
    """``iterations`` of fit -> optimise -> add for one optimiser at one gait.

    ``data`` (the runs F is fitted on) is extended in place. Returns one dict per iteration: ``run``,
    ``model`` (the F that drove it), ``train_rms`` and ``held_out_rms`` (3,) of F's one-step prediction,
    ``check`` (the dense-grid comparison), ``n_train_runs``. ``stabiliser``: the feedback the optimised
    walks carry (None: none).
    """
    inp = INPUT_OF[spec.kind]
    out = []
    for it in range(1, iterations + 1):
        t0 = time.perf_counter()
        model = make_model(inp)
        sensors = tuple(getattr(model, "sensors", ("gyro",)))
        model.fit(training_pairs(data, inp, sensors))
        policy = make_policy(spec.kind, spec.build(), model, replay, gait, s.check_every, joint_step(s))
        log.info("%s iteration %d: F fitted on %d runs and the optimiser set up in %.1f s; its walk starts",
                 prefix, it, len(data), time.perf_counter() - t0)
        run = execute(sim, replay, policy, f"{prefix}_iter{it}", s, gait.duration_s, progress, stabiliser)
        held = training_pairs([run], inp, sensors)
        held_rms = model.one_step_error(held).tolist() if held else [float("nan")] * 3
        res = {"run": run, "model": model, "train_rms": np.asarray(model.train_rms_).tolist(),
               "held_out_rms": held_rms, "check": check_summary(policy.checks), "n_train_runs": len(data)}
        log.info("%s iteration %d: F one-step RMS train %s held-out %s; fell %s", prefix, it,
                 np.round(res["train_rms"], 4), np.round(held_rms, 4), run.extras["fell"])
        out.append(res)
        data.append(run)
        if on_run is not None:
            on_run(run)
    return out
