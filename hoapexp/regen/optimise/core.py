"""What the phase and the latent optimiser share: their settings, the objective's terms, the grid over the
phase interval, the NLP's solver, and the per-step record (solve times, fallbacks).

Each control step of either optimiser is grid -> NLP -> fallback: the objective on a coarse grid of the
interval (one vectorised CasADi call), one small NLP started from the grid's best point, the better of the
two returned, and the grid's best where the NLP fails (``info['fallback_used']``; a step never raises on
solver trouble). The interval is (theta_{t-1} + floor, theta_{t-1} + floor + eps_theta]: the optimiser's
variable is ``s`` in [s_min, 1], theta_t = theta'_{t-1} + eps_theta * s, with theta'_{t-1} = theta_{t-1} +
floor (the policy shifts the phases it passes by the floor, see :mod:`hoapexp.regen.control.optimised`).
"""

from __future__ import annotations

import logging
import math
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass

import casadi
import numpy as np

from hoapexp.errors import ConfigError, DataError
from hoapexp.params import Check, Component, Constraint, Flag, Number, OneOf
from hoapexp.regen.objective.terms import Candidates, Objective
from hoapexp.regen.optimise.nlp import QPSOLS, SOLVERS

log = logging.getLogger(__name__)


def _eps_ok(v) -> bool:
    try:
        return math.isfinite(float(v)) and 0.0 < float(v) < 2.0 * math.pi and not isinstance(v, bool | str)
    except (TypeError, ValueError):
        return False


#: the settings both optimisers have, each with its constraint
COMMON: dict[str, Constraint] = {
    "eps_theta": Check(_eps_ok, "a number in the open interval (0, 2 pi)", ("bad!", 0.0, 2 * math.pi, None)),
    "solver": OneOf(*SOLVERS),
    "n_grid": Number(2, integer=True),
    "dense_grid": Number(2, integer=True),
    "compile": Flag(),
    "max_iter": Number(1, integer=True),
    "tol": Number(0, low_open=True),
    "s_min": Number(0, 1, low_open=True, high_open=True, note="below 1/n_grid"),
    "hessian": OneOf("exact", "limited-memory"),
    "qpsol": OneOf(*QPSOLS),
    "horizon": Number(1, 200, integer=True, note="1: the one-step objective"),
    "rollout_rate": OneOf("nominal", "held"),
    "terms": Check(lambda v: v is None or (isinstance(v, Sequence) and not isinstance(v, str)),
                   "a list of cost terms, or null (the papers' Gamma on the predicted gyro)"),
}


#: where theta'_{t-1} and the objective's scale sit in a step NLP's parameter vector (:class:`StepParams`)
PREV, SCALE = 0, 1


@dataclass(frozen=True)
class StepParams:
    """The layout of a step NLP's parameter vector ``p``, by name, in this order:

    theta'_{t-1} (at :data:`PREV`: theta_{t-1} plus the policy's shift), the objective's scale (at
    :data:`SCALE`, set per solve from the grid), ``state`` F's sensory history (``n_state`` values),
    ``past`` F's past inputs (the past phases or latent points, ``n_past`` values), ``z_prev`` the last
    latent point (``n_zprev`` values: 3 for the latent optimiser, 0 for the phase one) and the terms'
    per-step values (from ``extra_at``, ``n_extra`` of them)."""

    n_state: int
    n_past: int
    n_extra: int
    n_zprev: int = 0

    @property
    def state(self) -> slice:
        return slice(SCALE + 1, SCALE + 1 + self.n_state)

    @property
    def past_at(self) -> int:
        return self.state.stop

    @property
    def past(self) -> slice:
        return self.past_first(self.n_past)

    def past_first(self, k: int) -> slice:
        """The first ``k`` values of ``past`` (the most recent first)."""
        return slice(self.past_at, self.past_at + k)

    @property
    def z_prev(self) -> slice:
        at = self.past_at + self.n_past
        return slice(at, at + self.n_zprev)

    @property
    def extra_at(self) -> int:
        return self.past_at + self.n_past + self.n_zprev

    @property
    def size(self) -> int:
        return self.extra_at + self.n_extra

    def pack(self, prev: float, state, past, extra, z_prev=()) -> np.ndarray:
        """``p`` for one step (at ``SCALE`` 1 until the solve sets it)."""
        return np.concatenate([[float(prev), 1.0], state, past, z_prev, extra])


class StepOptimiser(Component):
    """The settings and per-step bookkeeping of a grid + NLP optimiser (see the module's docstring).

    ``terms``: the objective (:mod:`hoapexp.regen.objective`; None: the papers' Gamma on the predicted
    gyro). A subclass's ``__init__`` stores its settings and calls :meth:`check_params` (``params``: its
    constraints, :data:`COMMON` among them); its ``setup`` calls :meth:`_setup_objective` once it knows F."""

    kind = "optimiser"

    def _check_together(self) -> None:
        if self.compile and shutil.which("gcc") is None:
            raise ConfigError("compile", self.compile, "false here: compiling needs gcc on the PATH (install "
                              "it, e.g. apt install gcc, or set compile=false)")
        if not self.s_min < 1.0 / self.n_grid:
            raise ConfigError("s_min", self.s_min, f"a number in (0, 1/n_grid = {1.0 / self.n_grid})")

    def _stored(self, **values) -> None:
        """Store the settings, check them, and keep eps_theta and the terms in the form the steps use."""
        for k, v in values.items():
            setattr(self, k, v)
        self.check_params()
        self.eps_theta = float(self.eps_theta)
        self.terms = None if self.terms is None else list(self.terms)

    def _setup_objective(self, model, rollout_step, history_shift: float, own: tuple[str, ...] = ()) -> None:
        """The model's state and the objective's terms against it (ConfigError where they do not fit)."""
        ok_step = rollout_step is not None and np.isfinite(rollout_step) and rollout_step > 0
        if self.horizon > 1 and not ok_step:
            raise ConfigError("horizon", self.horizon, "1, or a positive rollout_step (the gait's nominal "
                              "phase step) with it")
        self.rollout_step_ = float(rollout_step) if ok_step else float("nan")
        self.history_shift_ = float(history_shift)
        self.order_ = int(model.order)
        self.ns_ = int(getattr(model, "state_dim", 3))  # values per sensory-state sample (3: the gyro)
        self.sensors_ = tuple(getattr(model, "sensors", ("gyro",)))
        self.objective_ = Objective(self.terms, self.horizon, self.sensors_, own)
        if self.objective_.phase_terms and not ok_step:
            raise ConfigError("terms", [type(t).__name__ for t in self.objective_.phase_terms],
                              "phase terms need setup(rollout_step > 0), the gait's nominal phase step")
        self.grid_s_ = np.concatenate([[self.s_min], np.arange(1, self.n_grid + 1) / self.n_grid])
        self.dense_s_ = np.arange(1, self.dense_grid + 1) / self.dense_grid
        self.solve_times_: list[float] = []
        self.fallback_steps_: list[int] = []

    @property
    def reads(self) -> tuple[str, ...]:
        """The per-step values ``step`` takes as ``extra``, in this order (see
        :data:`hoapexp.regen.objective.terms.READS`)."""
        return self.objective_.reads if hasattr(self, "objective_") else ()

    @property
    def n_extra(self) -> int:
        return len(self.reads)

    def _candidates(self, theta, step, p, extra_at: int, own: dict | None = None) -> Candidates:
        """The phase terms' view of candidates ``theta`` (their ``step``) with the per-step values at the end
        of ``p`` (from ``extra_at`` on) and the optimiser's ``own``."""
        values = dict(own or {})
        for i, name in enumerate(self.reads):
            values[name] = p[extra_at + i]
        return Candidates(theta, step, self.rollout_step_, values)

    def _extra(self, extra) -> np.ndarray:
        ex = np.zeros(0) if extra is None else np.asarray(extra, dtype=float).ravel()
        if ex.size != self.n_extra:
            raise DataError("extra", f"has {ex.size} values, expected {self.n_extra}",
                            "pass the objective's per-step values: " + (", ".join(self.reads) or "none"))
        return ex

    def _finish(self, info: dict, t0: float, what: str) -> None:
        """Record the step's solve time and a fallback (with a warning naming the step)."""
        info["solve_time_s"] = time.perf_counter() - t0
        self.solve_times_.append(info["solve_time_s"])
        if info["fallback_used"]:
            self.fallback_steps_.append(len(self.solve_times_) - 1)
            log.warning("%s NLP failed at step %d (%s): using the grid's best %s", self.kind,
                        len(self.solve_times_) - 1, info["status"], what)


def roll_out(call, state, inputs, horizon: int, n_state: int, cost, tangent=None, d_state=None):
    """F rolled out ``horizon`` steps, the receding-horizon objective of both optimisers.

    At step h F is called on the sensory history ``state`` (columns of ``n_state * order`` values, newest
    sample first) and ``inputs(h)`` (its command history and that history's tangent); its prediction then
    becomes the history's newest sample and the oldest drops out. ``call(state, d_state, u, du)`` -> (the
    prediction, its tangent or None). Returns (sum_h ``cost(h, w_h)``, sum_h ``tangent(h, w_h, dw_h)``, or
    None without ``tangent``); ``d_state``: the history's tangent (with ``tangent``)."""
    keep = state.shape[0] - n_state
    total = d_total = None
    for h in range(horizon):
        u, du = inputs(h)
        w, dw = call(state, d_state, u, du)
        c = cost(h, w)
        total = c if total is None else total + c
        if tangent is not None:
            dc = tangent(h, w, dw)
            d_total = dc if d_total is None else d_total + dc
        if h + 1 < horizon:
            state = casadi.vertcat(w, state[:keep, :])
            if tangent is not None:
                d_state = casadi.vertcat(dw, d_state[:keep, :])
    return total, d_total


def grid_info(best_f: float, **more) -> dict:
    """A step's info before the NLP: the grid's answer."""
    info = {"status": "grid", "success": True, "fallback_used": False, "n_iter": 0, "grid_objective": best_f,
            **more, "source": "grid"}
    if not np.isfinite(best_f):
        info.update(status="Gamma not finite on the grid", success=False, fallback_used=True)
    return info
