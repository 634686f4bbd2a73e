"""The learning loop (paper 1 section 5): explore, fit F, run the optimised controller, add, refit.

Iteration 0 records ``exploration_runs`` replays whose phase advances by seeded random steps in
(0, eps_theta], so that F sees varied actions (and the plain replay, the baseline, is added too). Each
iteration i = 1..iterations fits F on every run so far (its walking part, up to a fall), reports F's
one-step error on the run it then drives (held out: not yet in the training data), runs the optimised
controller in MuJoCo and adds the run. F's input is theta for the phase optimiser and z for latent3d.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hoapexp.errors import ConfigError, DataError, is_number
from hoapexp.regen.execute import ConstantRate, RandomLatent, RandomRate, Run, run_policy
from hoapexp.regen.policies import LatentPolicy, PhasePolicy, ShiftedPhaseModel, check_summary
from hoapexp.regen.replay import ActionReplay
from hoapexp.regen.sensors import recording_state
from hoapexp.regen.walk_metrics import walking_window
from hoapexp.sim.simulator import Simulator

log = logging.getLogger("hoapexp")

OPTIMISERS = ("phase", "latent3d")
INPUT_OF = {"phase": "theta", "latent3d": "z"}


@dataclass
class LoopSettings:
    """duration_s of each optimised/baseline run's walk; explore_duration_s of each exploration run (None:
    duration_s); control_dt, blend_s, max_joint_speed of the execution; seed of the exploration;
    check_every: compare the optimiser with its dense grid every this many steps (0: never); rate_cost:
    lambda_rate of :class:`~hoapexp.regen.rate_cost.RatePhaseOptimiser` (0: the papers' objective);
    explore_hold_steps: control steps each random exploration step is held for (1: a new one every step);
    lag_cost, lag_steps: lambda_lag of the same optimiser and its lag scale in nominal steps (a pull towards
    the plain replay's schedule; 0: none); lag_integral_steps: integral action on that pull
    (:class:`~hoapexp.regen.policies.PhasePolicy`; 0: none); latent_lag_cost: the same pull for latent3d
    (on its theta_t, the same lag_steps; 0: none); rate_change_cost: lambda_change of the phase optimiser's
    RatePhaseOptimiser, a cost on changing its phase step from one step to the next (0: none);
    latent_explore_runs: exploration runs for the latent optimiser's F alone, each also moving the latent
    point inside the optimiser's tube around the curve (:class:`~hoapexp.regen.execute.RandomLatent`;
    0: none, F(z) sees only postures on the curve before its first iteration); latent_explore_hold_steps:
    explore_hold_steps for the latent optimiser's F (None: the same; another value gives it exploration
    runs of its own, see :meth:`hold_of`; the faster gaits' exploration run too)."""

    duration_s: float = 20.0
    iterations: int = 3
    exploration_runs: int = 2
    explore_duration_s: float | None = None
    control_dt: float = 0.01
    blend_s: float = 1.0
    max_joint_speed: float = 5.0
    seed: int = 0
    check_every: int = 20
    progress: bool = False
    rate_cost: float = 0.0
    explore_hold_steps: int = 1
    lag_cost: float = 0.0
    lag_steps: float = 10.0
    lag_integral_steps: float = 0.0
    latent_lag_cost: float = 0.0
    rate_change_cost: float = 0.0
    latent_explore_runs: int = 0
    latent_explore_hold_steps: int | None = None

    def __post_init__(self):
        if not (isinstance(self.explore_hold_steps, int) and self.explore_hold_steps >= 1):
            raise ConfigError("regen.explore_hold_steps", self.explore_hold_steps, "an integer >= 1")
        h = self.latent_explore_hold_steps
        if h is not None and not (isinstance(h, int) and not isinstance(h, bool) and h >= 1):
            raise ConfigError("regen.latent_explore_hold_steps", h,
                              "an integer >= 1, or null (regen.explore_hold_steps)")
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise ConfigError("regen.iterations", self.iterations, "an integer >= 1")
        if not (isinstance(self.exploration_runs, int) and self.exploration_runs >= 0):
            raise ConfigError("regen.exploration_runs", self.exploration_runs, "an integer >= 0")
        if not self.duration_s > 0:
            raise ConfigError("regen.duration_s", self.duration_s, "a positive number of seconds")
        if not (isinstance(self.rate_cost, int | float) and self.rate_cost >= 0):
            raise ConfigError("regen.rate_cost", self.rate_cost, "a number >= 0")
        if not (is_number(self.lag_cost) and self.lag_cost >= 0):
            raise ConfigError("regen.lag_cost", self.lag_cost, "a number >= 0 (0: no pull to the schedule)")
        if not (is_number(self.latent_lag_cost) and self.latent_lag_cost >= 0):
            raise ConfigError("regen.latent_lag_cost", self.latent_lag_cost, "a number >= 0 (0: no pull)")
        if not (is_number(self.lag_steps) and self.lag_steps > 0):
            raise ConfigError("regen.lag_steps", self.lag_steps, "a positive number of nominal phase steps")
        if not (is_number(self.rate_change_cost) and self.rate_change_cost >= 0):
            raise ConfigError("regen.rate_change_cost", self.rate_change_cost, "a number >= 0 (0: none)")
        if not (isinstance(self.latent_explore_runs, int) and not isinstance(self.latent_explore_runs, bool)
                and self.latent_explore_runs >= 0):
            raise ConfigError("regen.latent_explore_runs", self.latent_explore_runs,
                              "an integer >= 0 (0: no exploration off the curve)")
        if not (is_number(self.lag_integral_steps) and self.lag_integral_steps >= 0):
            raise ConfigError("regen.lag_integral_steps", self.lag_integral_steps,
                              "a number of control steps >= 0 (0: no integral action)")

    def hold_of(self, kind: str) -> int:
        """The exploration's hold for optimiser ``kind``'s F: explore_hold_steps, or for latent3d
        latent_explore_hold_steps where set."""
        if kind == "latent3d" and self.latent_explore_hold_steps is not None:
            return self.latent_explore_hold_steps
        return self.explore_hold_steps

    def lag_cost_of(self, kind: str) -> float:
        """The lag cost of optimiser ``kind``: lag_cost for phase, latent_lag_cost for latent3d."""
        return self.lag_cost if kind == "phase" else self.latent_lag_cost


def training_pairs(
    runs: list[Run], input: str, sensors: tuple[str, ...] = ("gyro",)
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each run's walking part as (sensory state (T, ns), theta (T,) or z (T, 3)) for ``TimeDelayRBF.fit``
    (the state of :func:`hoapexp.regen.sensors.recording_state`; the gyro (T, 3) by default)."""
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


def execute(
    sim: Simulator, replay: ActionReplay, policy, name: str, s: LoopSettings, duration_s: float | None = None
) -> Run:
    return run_policy(
        sim,
        replay,
        policy,
        duration_s or s.duration_s,
        name,
        control_dt=s.control_dt,
        blend_s=s.blend_s,
        max_joint_speed=s.max_joint_speed,
        progress=s.progress,
    )


def baseline_run(
    sim, replay: ActionReplay, s: LoopSettings, speed: float = 1.0, name: str = "baseline"
) -> Run:
    """The plain replay at ``speed`` times the action's own phase rate."""
    return execute(sim, replay, ConstantRate(replay.phase_rate * s.control_dt * speed), name, s)


def exploration(
    sim,
    replay: ActionReplay,
    s: LoopSettings,
    eps_theta: float,
    prefix: str = "explore",
    seed_offset: int = 0,
    delta: float = 0.0,
) -> list[Run]:
    """``s.exploration_runs`` replays with random phase steps in (delta, delta + eps_theta], seeds
    seed+offset+i."""
    return [
        execute(
            sim,
            replay,
            RandomRate(eps_theta + delta, s.seed + seed_offset + i, low=delta, hold=s.explore_hold_steps),
            f"{prefix}{i}",
            s,
            s.explore_duration_s,
        )
        for i in range(s.exploration_runs)
    ]


def latent_exploration(
    sim, replay: ActionReplay, s: LoopSettings, eps_theta: float, radius: float, delta: float = 0.0,
    prefix: str = "explore_latent",
) -> list[Run]:
    """``s.latent_explore_runs`` replays with random phase steps in (delta, delta + eps_theta] and random
    offsets from the curve of at most ``radius`` (the latent optimiser's tube), seeds seed+500+i, each
    latent point's decoded joints inside their limits."""
    lo, hi = replay.channel_limits()

    def feasible(z: np.ndarray) -> bool:
        q = replay.pipeline.decode(np.asarray(z, float)[None])[0]
        return bool(np.all(q >= lo) and np.all(q <= hi))

    return [
        execute(
            sim,
            replay,
            RandomLatent(eps_theta + delta, s.seed + 500 + i, radius, replay.z_of_theta, feasible, low=delta,
                         hold=s.explore_hold_steps),
            f"{prefix}{i}",
            s,
            s.explore_duration_s,
        )
        for i in range(s.latent_explore_runs)
    ]


def make_policy(kind: str, optimiser, model, replay: ActionReplay, check_every: int, delta: float = 0.0,
                rate_cost: float = 0.0, step_nominal: float | None = None, lag_cost: float = 0.0,
                lag_steps: float = 10.0, lag_integral_steps: float = 0.0, rate_change_cost: float = 0.0):
    """Set ``optimiser`` up on the fitted F ``model`` and wrap it as a policy whose phase interval is
    (theta_{t-1} + delta, theta_{t-1} + delta + eps_theta]. ``rate_cost`` > 0 (phase only): the objective
    also pays for leaving the nominal phase step ``step_nominal``; ``lag_cost`` > 0: for falling behind
    (or running ahead of) the plain replay's phase, ``lag_steps`` nominal steps costing ``lag_cost`` (see
    :mod:`hoapexp.regen.rate_cost`), with integral action over ``lag_integral_steps`` (0: none; the
    reference runs at most lag_steps nominal steps ahead). For latent3d the lag cost is on the phase of its
    curve point (no integral action, no rate cost). ``rate_change_cost`` > 0 (phase only): a cost on changing
    the phase step from one step to the next."""
    if kind == "phase":
        if rate_cost > 0 or lag_cost > 0 or rate_change_cost > 0:
            from hoapexp.regen.rate_cost import RatePhaseOptimiser

            optimiser = RatePhaseOptimiser.like(optimiser, lambda_rate=rate_cost, step_nominal=step_nominal,
                                                delta=delta, lambda_lag=lag_cost,
                                                lag_scale=lag_steps * step_nominal,
                                                lambda_change=rate_change_cost)
        optimiser.setup(ShiftedPhaseModel(model, delta), rollout_step=step_nominal, history_shift=delta)
        return PhasePolicy(optimiser, check_every, delta, reference_step=step_nominal or 0.0,
                           lag_integral_steps=lag_integral_steps,
                           lag_limit=lag_steps * (step_nominal or 1.0))
    lo, hi = replay.channel_limits()
    p = replay.pipeline
    if lag_cost > 0:
        optimiser.lambda_lag, optimiser.lag_scale = float(lag_cost), lag_steps * step_nominal
    optimiser.setup(model, replay.curve_layers(), replay.decoder_layers(), p.mean, p.std, lo, hi,
                    rollout_step=float(step_nominal) if step_nominal else float("nan"), history_shift=delta)
    return LatentPolicy(optimiser, replay.z_of_theta, check_every, delta, reference_step=step_nominal or 0.0)


def learning_loop(
    sim: Simulator,
    replay: ActionReplay,
    kind: str,
    make_model: Callable[[str], object],
    make_optimiser: Callable[[], object],
    data: list[Run],
    s: LoopSettings,
    iterations: int | None = None,
    prefix: str | None = None,
    delta: float = 0.0,
    on_run: Callable[[Run], None] | None = None,
    speed: float = 1.0,
) -> list[dict]:
    """Iterations of fit -> optimise -> add for one optimiser ``kind`` ("phase" | "latent3d").

    ``data`` (the runs F is fitted on) is extended in place. Returns one dict per iteration: ``run``,
    ``model`` (the F that drove it), ``train_rms`` and ``held_out_rms`` (3,) of F's one-step prediction,
    ``check`` (the dense-grid comparison), ``n_train_runs``. ``speed``: the gait's speed-up (the rate
    cost's nominal step is ``speed`` times the action's own).
    """
    if kind not in OPTIMISERS:
        raise ConfigError("regen.optimisers", kind, "each one of " + ", ".join(OPTIMISERS))
    prefix = prefix or kind
    out = []
    for it in range(1, (iterations or s.iterations) + 1):
        model = make_model(INPUT_OF[kind])
        sensors = tuple(getattr(model, "sensors", ("gyro",)))
        model.fit(training_pairs(data, INPUT_OF[kind], sensors))
        policy = make_policy(kind, make_optimiser(), model, replay, s.check_every, delta, s.rate_cost,
                             replay.phase_rate * s.control_dt * speed, s.lag_cost_of(kind), s.lag_steps,
                             s.lag_integral_steps, s.rate_change_cost)
        run = execute(sim, replay, policy, f"{prefix}_iter{it}", s)
        held = training_pairs([run], INPUT_OF[kind], sensors)
        held_rms = model.one_step_error(held).tolist() if held else [float("nan")] * 3
        res = {
            "run": run,
            "model": model,
            "train_rms": np.asarray(model.train_rms_).tolist(),
            "held_out_rms": held_rms,
            "check": check_summary(policy.checks),
            "n_train_runs": len(data),
        }
        log.info(
            "%s iteration %d: F one-step RMS train %s held-out %s; fell %s",
            prefix,
            it,
            np.round(res["train_rms"], 4),
            np.round(held_rms, 4),
            run.extras["fell"],
        )
        out.append(res)
        data.append(run)
        if on_run is not None:
            on_run(run)
    return out
