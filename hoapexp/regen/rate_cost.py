"""The phase optimiser with a cost on leaving the action's own phase rate (beyond the papers).

The papers' one-step objective Gamma = sum_i l_i w_i^2 sees one control step ahead: a step that shortens
the next gyro reading wins even when it stalls the gait (the smallest step) or rushes it, and the walk then
slows or falls a few steps later. :class:`RatePhaseOptimiser` adds

    lambda_rate * ((theta_t - theta_{t-1}) / step_nominal - 1)^2

to Gamma, in the same CasADi expression (so the coarse grid, the NLP and the dense-grid check all see it):
a soft pull towards the nominal rate instead of a hard floor on the interval. With ``lambda_rate = 0`` it
is :class:`~hoapexp.regen.optim_phase.PhaseOptimiser` itself.

The step is measured in true phases: with a policy floor ``delta`` (see
:class:`hoapexp.regen.policies.ShiftedPhaseModel`) the optimiser's step ``eps_theta * s`` is
``theta_t - theta_{t-1} - delta``.
"""

from __future__ import annotations

import inspect

from hoapexp.errors import ConfigError
from hoapexp.regen.optim_phase import PhaseOptimiser


class RatePhaseOptimiser(PhaseOptimiser):
    """PhaseOptimiser whose objective adds ``lambda_rate * ((delta + eps_theta s) / step_nominal - 1)^2``.

    Parameters (beyond PhaseOptimiser's): ``lambda_rate`` >= 0; ``step_nominal`` > 0 the action's own phase
    step per control step (rad); ``delta`` >= 0 the policy's floor (rad).
    """

    def __init__(self, lambda_rate: float = 0.0, step_nominal: float = 0.05, delta: float = 0.0, **kwargs):
        super().__init__(**kwargs)
        if not (isinstance(lambda_rate, int | float) and lambda_rate >= 0):
            raise ConfigError("regen.rate_cost", lambda_rate, "a number >= 0")
        if not step_nominal > 0:
            raise ConfigError("regen.rate_cost", step_nominal, "a positive nominal phase step")
        self.lambda_rate = float(lambda_rate)
        self.step_nominal = float(step_nominal)
        self.delta = float(delta)

    @classmethod
    def like(cls, opt: PhaseOptimiser, **extra) -> RatePhaseOptimiser:
        """A RatePhaseOptimiser with ``opt``'s hyper-parameters and ``extra``."""
        names = [n for n in inspect.signature(PhaseOptimiser.__init__).parameters if n != "self"]
        return cls(**{n: getattr(opt, n) for n in names}, **extra)

    def _gamma_expr(self, s, p, F=None):
        gamma = super()._gamma_expr(s, p, F)
        if self.lambda_rate == 0.0:
            return gamma
        r = (self.delta + self.eps_theta * s) / self.step_nominal - 1.0
        return gamma + self.lambda_rate * r**2
