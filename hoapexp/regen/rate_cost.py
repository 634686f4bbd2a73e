"""The phase optimiser with costs on leaving the action's own phase rate or schedule (beyond the papers).

The papers' one-step objective Gamma = sum_i l_i w_i^2 sees one control step ahead: a step that shortens
the next gyro reading wins even when it stalls the gait (the smallest step) or rushes it, and the walk then
slows or falls a few steps later. :class:`RatePhaseOptimiser` adds

    lambda_rate * ((theta_t - theta_{t-1}) / step_nominal - 1)^2

to Gamma, in the same CasADi expression (so the coarse grid, the NLP and the dense-grid check all see it):
a soft pull towards the nominal rate instead of a hard floor on the interval,

    lambda_change * ((theta_t - theta_{t-1}) - (theta_{t-1} - theta_{t-2}))^2 / step_nominal^2

a cost on changing the rate from one step to the next (it damps the phase step's fluctuation), and

    lambda_lag * ((theta_ref_t - theta_t) / lag_scale)^2

with theta_ref_t the phase the plain replay would have reached by step t (the policy advances it by the
nominal step every step and passes it as the step's ``extra``): a pull towards the action's own schedule.
The rate cost charges every step for leaving the nominal rate; the lag cost lets the optimiser slow where
the predicted gyro is high as long as it catches up where it is low, so that the walk keeps its distance
(the horizon's later steps run at the nominal rate, so the lag after theta_t is the lag the whole horizon
keeps). With both weights 0 it is :class:`~hoapexp.regen.optim_phase.PhaseOptimiser` itself.

The step is measured in true phases: with a policy floor ``delta`` (see
:class:`hoapexp.regen.policies.ShiftedPhaseModel`) the optimiser's step ``eps_theta * s`` is
``theta_t - theta_{t-1} - delta``.
"""

from __future__ import annotations

import inspect

from hoapexp.errors import ConfigError, is_number
from hoapexp.regen.optim_phase import PhaseOptimiser


def lag_term(lambda_lag: float, theta_ref, theta, lag_scale: float):
    """lambda_lag * ((theta_ref - theta) / lag_scale)^2: the pull towards the plain replay's schedule, of the
    phase optimiser here and of the latent one alike; numbers or CasADi expressions (a row of candidates)."""
    return lambda_lag * ((theta_ref - theta) / lag_scale) ** 2


class RatePhaseOptimiser(PhaseOptimiser):
    """PhaseOptimiser whose objective adds ``lambda_rate * ((delta + eps_theta s) / step_nominal - 1)^2``,
    ``lambda_lag * ((theta_ref_t - theta_t) / lag_scale)^2`` and
    ``lambda_change * ((step_t - step_{t-1}) / step_nominal)^2`` (step_t = theta_t - theta_{t-1}: needs an F
    of order >= 3).

    Parameters (beyond PhaseOptimiser's): ``lambda_rate`` >= 0; ``step_nominal`` > 0 the action's own phase
    step per control step (rad); ``delta`` >= 0 the policy's floor (rad); ``lambda_lag`` >= 0;
    ``lag_scale`` > 0 the lag (rad) that costs ``lambda_lag``; ``lambda_change`` >= 0. With ``lambda_lag``
    > 0, ``step`` takes ``extra=[theta_ref_t]`` (``n_extra`` = 1).
    """

    def __init__(self, lambda_rate: float = 0.0, step_nominal: float = 0.05, delta: float = 0.0,
                 lambda_lag: float = 0.0, lag_scale: float = 0.5, lambda_change: float = 0.0, **kwargs):
        super().__init__(**kwargs)
        if not (isinstance(lambda_rate, int | float) and lambda_rate >= 0):
            raise ConfigError("regen.rate_cost", lambda_rate, "a number >= 0")
        if not step_nominal > 0:
            raise ConfigError("regen.rate_cost", step_nominal, "a positive nominal phase step")
        if not (is_number(lambda_lag) and lambda_lag >= 0):
            raise ConfigError("regen.lag_cost", lambda_lag, "a number >= 0")
        if not (isinstance(lag_scale, int | float) and lag_scale > 0):
            raise ConfigError("regen.lag_steps", lag_scale, "a positive lag")
        if not (is_number(lambda_change) and lambda_change >= 0):
            raise ConfigError("regen.rate_change_cost", lambda_change, "a number >= 0")
        self.lambda_rate = float(lambda_rate)
        self.lambda_change = float(lambda_change)
        self.step_nominal = float(step_nominal)
        self.delta = float(delta)
        self.lambda_lag = float(lambda_lag)
        self.lag_scale = float(lag_scale)

    @property
    def n_extra(self) -> int:
        return 1 if self.lambda_lag > 0 else 0

    @classmethod
    def like(cls, opt: PhaseOptimiser, **extra) -> RatePhaseOptimiser:
        """A RatePhaseOptimiser with ``opt``'s hyper-parameters and ``extra``."""
        names = [n for n in inspect.signature(PhaseOptimiser.__init__).parameters if n != "self"]
        return cls(**{n: getattr(opt, n) for n in names}, **extra)

    def _extra_cost(self, s, p):
        gamma = super()._extra_cost(s, p)
        if self.lambda_rate > 0.0:
            r = (self.delta + self.eps_theta * s) / self.step_nominal - 1.0
            gamma = gamma + self.lambda_rate * r**2
        if self.lambda_change > 0.0:
            if self.n_past_ < 2:
                raise ConfigError("regen.rate_change_cost", self.lambda_change,
                                  "0 with an F of order < 3 (the cost needs theta_{t-1} and theta_{t-2})")
            i = 2 + self.ns_ * self.order_  # theta_{t-1} + delta, then theta_{t-2} + delta, in p
            c = (self.delta + self.eps_theta * s - (p[i] - p[i + 1])) / self.step_nominal
            gamma = gamma + self.lambda_change * c**2
        if self.lambda_lag > 0.0:
            ref = p[self.extra_at_]  # theta_ref_t, the step's extra
            gamma = gamma + lag_term(self.lambda_lag, ref, p[0] + self.eps_theta * s, self.lag_scale)
        return gamma
