"""Cost terms of the per-step optimisers' objective; an objective is a list of them, each with its weight.

Two kinds, which both optimisers (:mod:`hoapexp.regen.optimise`) take alike:

- :class:`Predicted`: weights on a channel of F's predicted sensory state, summed over the rollout's steps.
  On the gyro it is the papers' Gamma = lx w_x^2 + ly w_y^2 + lz w_z^2 (paper 1 Eqs 9-11); on ``angmom``
  it lowers the whole body's predicted angular momentum, on ``tilt`` the torso's roll and pitch (each
  channel must be one of ``sensorimotor.sensors``; :mod:`hoapexp.regen.model.sensors`).
- :class:`Progress`: a reward on the walk's predicted progress, the base's velocity (the ``vel`` channel)
  along the way the walk goes, summed over the rollout (beyond the papers): without it every objective of
  the predicted gyro prefers the slowest pace it is allowed.
- :class:`Rate`, :class:`RateChange`, :class:`Lag`: functions of the step's phase itself (beyond the
  papers). The one-step Gamma sees one control step ahead: a step that shortens the next gyro reading wins
  even when it stalls the gait or rushes it. ``Rate`` pulls the phase step towards the gait's nominal one,
  ``RateChange`` damps its change from one step to the next, ``Lag`` pulls the phase towards the plain
  replay's schedule, so that the optimiser may slow where the predicted gyro is high if it catches up where
  it is low, and the walk keeps its distance.

A term of the second kind builds a CasADi expression from a :class:`Candidates` (theta_t, its step, what
the step reads); ``reads`` names the per-step values it needs beyond the optimiser's histories, which the
control policy passes (:mod:`hoapexp.regen.control.optimised`). A new term is one class here and its
entry in a ``conf/cost`` file. Terms raise ConfigError with their own parameter names; the study adds the
key path (``regen.cost.phase.lag.weight``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hoapexp.errors import ConfigError, is_number
from hoapexp.regen.model.sensors import WIDTHS

#: the per-step values a term may read: the plain replay's phase at this step (the policy's reference,
#: with the lag's integral action), and the last phase step theta_{t-1} - theta_{t-2}
READS = ("reference", "prev_step")


def _weight(value, key: str = "weight") -> float:
    if not (is_number(value) and np.isfinite(value) and value >= 0):
        raise ConfigError(key, value, "a finite number >= 0")
    return float(value)


def check_steps(steps, n_weights: int, horizon: int, key: str = "steps") -> tuple[int, ...] | None:
    """Per weight the first so many rollout steps it counts on, as a tuple (None stays None); a ConfigError
    unless it is one integer in [1, horizon] per weight."""
    if steps is None:
        return None
    want = (f"null, or one integer in [1, the optimiser's horizon, here {horizon}] per weight "
            f"({n_weights}): the rollout steps each weight counts on")
    if isinstance(steps, str) or not hasattr(steps, "__len__") or len(steps) != n_weights:
        raise ConfigError(key, steps, want)
    out = []
    for v in steps:
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 1 <= v <= horizon:
            raise ConfigError(key, list(steps), want)
        out.append(int(v))
    return tuple(out)


def step_weights(weights, steps: tuple[int, ...] | None, horizon: int) -> np.ndarray:
    """(horizon, len(weights)): rollout step h's weights, weight i set to 0 from step ``steps[i]`` on
    (None: every weight on every step)."""
    lam = np.asarray(weights, float)
    last = np.full(len(lam), horizon) if steps is None else np.asarray(steps)
    return np.where(np.arange(horizon)[:, None] < last[None, :], lam[None, :], 0.0)


class Predicted:
    """``sum_h sum_i weights_i y_{i,t+h}^2`` over the rollout's steps h, y the ``channel`` of F's predicted
    state (one weight per value of the channel: 3 for the gyro, 2 for tilt, ...); ``steps``: per weight the
    first so many rollout steps it counts on (null: all), e.g. [10, 10, 5] on the gyro: roll and pitch over
    10 steps, the yaw rate over the first 5."""

    def __init__(self, channel: str = "gyro", weights=(1.0, 1.0, 1.0), steps=None):
        if channel not in WIDTHS:
            raise ConfigError("channel", channel, "one of " + ", ".join(WIDTHS))
        ok = not isinstance(weights, str) and hasattr(weights, "__len__") and len(weights) == WIDTHS[channel]
        if not ok or not all(is_number(v) and np.isfinite(v) and v >= 0 for v in weights):
            raise ConfigError("weights", weights, f"{WIDTHS[channel]} finite numbers >= 0, one per value of "
                              f"the {channel} channel")
        if steps is not None and (isinstance(steps, str) or not hasattr(steps, "__len__")):
            raise ConfigError("steps", steps, "null, or a list of one integer per weight")
        self.channel, self.weights = channel, tuple(float(v) for v in weights)
        self.steps = None if steps is None else list(steps)

    def matrix(self, horizon: int, sensors) -> np.ndarray:
        """(horizon, ns): this term's weight on each value of the predicted state at each rollout step (the
        state's channels ``sensors`` in order); ConfigError where the channel is not sensed or ``steps``
        does not fit the horizon."""
        sensors = tuple(sensors)
        if self.channel not in sensors:
            raise ConfigError("channel", self.channel, f"a channel F predicts (sensorimotor.sensors: "
                              f"{', '.join(sensors)}); add it there or drop the term")
        steps = check_steps(self.steps, len(self.weights), horizon)
        at = sum(WIDTHS[c] for c in sensors[: sensors.index(self.channel)])
        out = np.zeros((horizon, sum(WIDTHS[c] for c in sensors)))
        out[:, at : at + len(self.weights)] = step_weights(self.weights, steps, horizon)
        return out


class Progress:
    """``-weight * sum_h direction . v_{t+h}`` over the rollout's steps h, v the ``vel`` channel of F's
    predicted state (the base's velocity in its heading frame, forward and left, m/s times 10): the
    predicted distance walked along ``direction`` (forward and left, normalised; null: the direction the
    action's 1x replay travels, which the walk study sets: forward for a walk, sideways for a side-step),
    paid for against the other terms. ``steps``: the first so many rollout steps it counts on (null: all)."""

    channel = "vel"

    def __init__(self, weight: float = 0.0, direction=None, steps: int | None = None):
        self.weight = _weight(weight)
        if direction is not None:
            ok = not isinstance(direction, str) and hasattr(direction, "__len__") and len(direction) == 2
            d = np.asarray(direction, float) if ok and all(is_number(v) for v in direction) else None
            if d is None or not np.isfinite(d).all() or np.linalg.norm(d) == 0:
                raise ConfigError("direction", direction, "null (the 1x replay's direction of travel) or two "
                                  "finite numbers, not both 0 (forward, left)")
            direction = (d / np.linalg.norm(d)).tolist()
        self.direction = direction
        if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int | np.integer)
                                  or steps < 1):
            raise ConfigError("steps", steps, "null (every rollout step) or an integer >= 1")
        self.steps = steps

    def matrix(self, horizon: int, sensors) -> np.ndarray:
        """(horizon, ns): the linear weight on each value of the predicted state at each rollout step
        (negative: a reward); ConfigError where F does not predict ``vel`` or the direction is unset."""
        sensors = tuple(sensors)
        if self.channel not in sensors:
            raise ConfigError("channel", self.channel, f"a channel F predicts (sensorimotor.sensors: "
                              f"{', '.join(sensors)}): a Progress term needs vel there")
        if self.direction is None:
            raise ConfigError("direction", None, "a direction of travel (the walk study sets the 1x "
                              "replay's); give two numbers (forward, left) elsewhere")
        if self.steps is not None and self.steps > horizon:
            raise ConfigError("steps", self.steps, f"null or an integer in [1, the horizon, here {horizon}]")
        at = sum(WIDTHS[c] for c in sensors[: sensors.index(self.channel)])
        out = np.zeros((horizon, sum(WIDTHS[c] for c in sensors)))
        n = horizon if self.steps is None else self.steps
        out[:n, at : at + 2] = -self.weight * np.asarray(self.direction, float)[None, :]
        return out


@dataclass
class Candidates:
    """What a phase term sees of one step's candidates (CasADi expressions, a row of candidates alike):
    ``theta`` theta_t, ``step`` theta_t - theta_{t-1}, ``step_nominal`` the gait's own phase step (rad per
    control step), ``values`` the per-step values of :data:`READS` the optimiser has (``prev_step`` from
    its own history where it keeps one)."""

    theta: object
    step: object
    step_nominal: float
    values: dict

    def read(self, name: str):
        return self.values[name]


class PhaseTerm:
    """A term on the step's phase: ``expr(c)`` of a :class:`Candidates`; ``reads``: what it needs of
    :data:`READS`."""

    reads: tuple[str, ...] = ()

    def expr(self, c: Candidates):
        raise NotImplementedError


class Rate(PhaseTerm):
    """``weight * (step / step_nominal - 1)^2``: a pull towards the gait's own phase rate."""

    def __init__(self, weight: float = 0.0):
        self.weight = _weight(weight)

    def expr(self, c: Candidates):
        r = c.step / c.step_nominal - 1.0
        return self.weight * r**2


class RateChange(PhaseTerm):
    """``weight * ((step_t - step_{t-1}) / step_nominal)^2``: a cost on changing the phase step from one
    control step to the next (it damps the step's fluctuation)."""

    reads = ("prev_step",)

    def __init__(self, weight: float = 0.0):
        self.weight = _weight(weight)

    def expr(self, c: Candidates):
        d = (c.step - c.read("prev_step")) / c.step_nominal
        return self.weight * d**2


class Lag(PhaseTerm):
    """``weight * ((theta_ref_t - theta_t) / (steps * step_nominal))^2``, theta_ref_t the phase the plain
    replay would have reached by step t: a pull towards the action's own schedule, ``steps`` nominal steps
    of lag costing ``weight``. ``integral_steps`` > 0: integral action, the reference runs ahead by the
    summed lag so far / integral_steps (at most ``steps`` nominal steps), so that a steady lag is worked off
    (the policy keeps that sum; 0: none)."""

    reads = ("reference",)

    def __init__(self, weight: float = 0.0, steps: float = 10.0, integral_steps: float = 0.0):
        self.weight = _weight(weight)
        if not (is_number(steps) and steps > 0):
            raise ConfigError("steps", steps, "a positive number of nominal phase steps")
        if not (is_number(integral_steps) and integral_steps >= 0):
            raise ConfigError("integral_steps", integral_steps, "a number of control steps >= 0 (0: none)")
        self.steps, self.integral_steps = float(steps), float(integral_steps)

    def expr(self, c: Candidates):
        return self.weight * ((c.read("reference") - c.theta) / (self.steps * c.step_nominal)) ** 2


def papers_gamma() -> list:
    """The papers' objective: Gamma on the predicted gyro, weights 1."""
    return [Predicted("gyro", (1.0, 1.0, 1.0))]


class Objective:
    """An optimiser's terms, split by kind: the :class:`Predicted` ones as one (horizon, nw) weight matrix
    on the squares of the predicted state, the :class:`Progress` ones as one (horizon, nw) matrix on the
    predicted state itself (``linear``; None without any), nw up to the last weighted value, the phase terms
    in their order, and the per-step values they read (the end of the optimiser's parameter vector, in
    :data:`READS` order)."""

    def __init__(self, terms, horizon: int, sensors, own: tuple[str, ...] = ()):
        terms = papers_gamma() if terms is None else list(terms)
        for t in terms:
            if not isinstance(t, Predicted | Progress | PhaseTerm):
                raise ConfigError("terms", type(t).__name__,
                                  "Predicted, Progress or phase terms (hoapexp.regen.objective)")
        pred = [t for t in terms if isinstance(t, Predicted)]
        if not pred:
            raise ConfigError("terms", [type(t).__name__ for t in terms],
                              "at least one Predicted term (the gyro F predicts)")
        W = sum(t.matrix(horizon, sensors) for t in pred)
        prog = [t for t in terms if isinstance(t, Progress)]
        L = sum(t.matrix(horizon, sensors) for t in prog) if prog else np.zeros_like(W)
        used = np.flatnonzero(np.any((W != 0) | (L != 0), axis=0))
        self.nw = max(3, int(used[-1]) + 1 if used.size else 3)
        self.weights = W[:, : self.nw]
        self.linear = L[:, : self.nw] if prog else None
        self.phase_terms = [t for t in terms if isinstance(t, PhaseTerm)]
        # the values the optimiser does not have itself (``own``) come per step from the policy
        wanted = {r for t in self.phase_terms for r in t.reads}
        self.reads = tuple(r for r in READS if r in wanted and r not in own)

    def rows(self) -> list:
        """Each rollout step's (1, nw) row of weights as CasADi DMs."""
        import casadi

        return [casadi.DM(row).T for row in self.weights]

    def step_cost(self, h: int, w):
        """Rollout step ``h``'s cost of the predicted states ``w`` (ns, N) as a (1, N) CasADi row: the
        squares' weights and, with Progress terms, the linear ones."""
        import casadi

        nw = self.nw
        out = casadi.mtimes(casadi.DM(self.weights[h]).T, w[:nw, :] ** 2)
        if self.linear is not None:
            out = out + casadi.mtimes(casadi.DM(self.linear[h]).T, w[:nw, :])
        return out

    def step_cost_tangent(self, h: int, w, dw):
        """The derivative of :meth:`step_cost` along the tangent ``dw`` of ``w``."""
        import casadi

        nw = self.nw
        out = casadi.mtimes(casadi.DM(self.weights[h]).T, 2 * w[:nw, :] * dw[:nw, :])
        if self.linear is not None:
            out = out + casadi.mtimes(casadi.DM(self.linear[h]).T, dw[:nw, :])
        return out

    def lag(self) -> Lag | None:
        """The lag term, if any (its policy keeps the reference and the integral action)."""
        return next((t for t in self.phase_terms if isinstance(t, Lag)), None)

    def phase_cost(self, c: Candidates):
        """The phase terms' sum for ``c`` (0.0 without any)."""
        total = 0.0
        for t in self.phase_terms:
            total = total + t.expr(c)
        return total
