"""The optimisers as control policies for :func:`hoapexp.regen.control.execute.run_policy`.

Each keeps the command history its optimiser needs (newest first) and, every ``check_every`` steps, runs the
optimiser's dense-grid search on the same histories, to check that the NLP's answer is the interval's best
and to time the grid beside it (``checks``).
"""

from __future__ import annotations

import time

import casadi
import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.regen.control.execute import Policy
from hoapexp.regen.model.rbf import JVP_IN


class ShiftedPhaseModel:
    """F seen through a phase floor ``delta``: the optimiser's phases are theta' = theta + delta for every
    past step, so its interval (theta'_{t-1}, theta'_{t-1} + eps] is (theta_{t-1} + delta,
    theta_{t-1} + delta + eps] in true phases, while F still gets the true theta_{t-1}, ...:
    F'(g, [theta_t, theta'_{t-1}, ...]) = F(g, [theta_t, theta'_{t-1} - delta, ...]).
    With delta = 0 it is F itself (the papers' interval)."""

    def __init__(self, model, delta: float):
        self.model, self.delta = model, float(delta)
        self.order, self.input = model.order, model.input
        self.sensors = tuple(getattr(model, "sensors", ("gyro",)))
        self.state_dim = int(getattr(model, "state_dim", 3))

    def member_models(self) -> list:
        ms = self.model.member_models() if hasattr(self.model, "member_models") else [self.model]
        return [self] if len(ms) == 1 else [ShiftedPhaseModel(m, self.delta) for m in ms]

    def to_casadi(self, name: str = "F", dense: bool = False, batch: int = 1) -> casadi.Function:
        F = self.model.to_casadi(dense=True, batch=batch) if dense else self.model.to_casadi()
        sym = casadi.MX if dense else casadi.SX
        g = sym.sym("state_hist", self.state_dim * self.order, batch)
        u = sym.sym("u_hist", self.order, batch)
        return casadi.Function(name, [g, u], [F(g, u - self._shift(batch))], ["state_hist", "u_hist"],
                               ["state_next"])

    def _shift(self, batch: int) -> casadi.DM:
        """What F' takes off the phases it is given: 0 for theta_t, delta for each past phase."""
        return casadi.repmat(casadi.DM([0.0] + [self.delta] * (self.order - 1)), 1, batch)

    def to_casadi_jvp(self, name: str = "F_jvp", batch: int = 1) -> casadi.Function:
        """F' and its forward directional derivative (the shift is a constant: tangents pass unchanged)."""
        J = self.model.to_casadi_jvp(batch=batch)
        g, dg = (casadi.MX.sym(k, self.state_dim * self.order, batch) for k in ("state_hist", "d_state_hist"))
        u, du = (casadi.MX.sym(k, self.order, batch) for k in ("u_hist", "d_u_hist"))
        return casadi.Function(name, [g, u, dg, du], list(J(g, u - self._shift(batch), dg, du)),
                               JVP_IN, ["state_next", "d_state_next"])


class _Optimised(Policy):
    """A policy around a set-up optimiser: the per-step values its objective reads
    (:data:`hoapexp.regen.objective.terms.READS`), and every ``check_every`` steps the dense-grid check.

    ``reference``: the plain replay's phase theta0 + (k + 1) x ``reference_step`` at step k (the lag term's
    schedule; ``reference_step`` the gait's nominal phase step). A lag term with ``integral_steps`` N > 0
    adds integral action: the reference runs ahead of the plain schedule by b_k = (sum of the lags
    theta_ref_j - theta_j of the steps so far) / N, kept within +- the term's ``steps`` nominal steps
    (anti-windup), so that a lag the gyro cost holds steady is worked off. ``prev_step``: the last phase
    step theta_{k-1} - theta_{k-2} (0 at the first step)."""

    def __init__(self, optimiser, check_every: int = 0, reference_step: float = 0.0):
        self.opt = optimiser
        self.order = int(optimiser.order_)
        self.sensors = tuple(optimiser.sensors_)
        self.check_every = int(check_every)
        self.checks: list[dict] = []
        self.reference_step = float(reference_step)
        lag = optimiser.objective_.lag()
        if "reference" in optimiser.reads and not self.reference_step > 0:
            raise ConfigError("reference_step", reference_step, "the nominal phase step (> 0): a lag term "
                              "pulls towards the plain replay's schedule")
        self.lag_integral_steps = lag.integral_steps if lag is not None else 0.0
        self.lag_limit = lag.steps * self.reference_step if lag is not None else float("inf")

    def _reset_values(self, theta0: float) -> None:
        self.theta0 = float(theta0)
        self.lag_sum = 0.0
        self.last_step = 0.0
        self.reference_bias: list[float] = []  # b_k of every step (0 without integral action)

    def _values(self, k: int) -> list[float] | None:
        """This step's ``extra`` for the optimiser (None: its objective reads nothing)."""
        if not self.opt.reads:
            return None
        out = []
        for name in self.opt.reads:
            if name == "reference":
                bias = 0.0
                if self.lag_integral_steps > 0:
                    bias = float(np.clip(self.lag_sum / self.lag_integral_steps, -self.lag_limit,
                                         self.lag_limit))
                self.reference_bias.append(bias)
                out.append(self._plain(k) + bias)
            else:  # prev_step
                out.append(self.last_step)
        return out

    def _plain(self, k: int) -> float:
        return self.theta0 + (k + 1) * self.reference_step

    def _advance(self, k: int, theta: float, theta_prev: float) -> None:
        if "reference" in self.opt.reads:
            self.lag_sum += self._plain(k) - theta
        self.last_step = theta - theta_prev

    def _check(self, k: int, f_opt: float, dense) -> None:
        if self.check_every > 0 and k % self.check_every == 0:
            t0 = time.perf_counter()
            theta_d, f_d = dense()
            self.checks.append(
                {
                    "step": k,
                    "objective": f_opt,
                    "dense_objective": f_d,
                    "dense_theta": theta_d,
                    "dense_ms": (time.perf_counter() - t0) * 1e3,
                }
            )


class PhasePolicy(_Optimised):
    """theta_k from :class:`~hoapexp.regen.optimise.phase.PhaseOptimiser` (set up on an F with input theta,
    wrapped in :class:`ShiftedPhaseModel` with the same ``delta``): the interval (theta_{k-1} + delta,
    theta_{k-1} + delta + eps_theta]."""

    def __init__(self, optimiser, check_every: int = 0, delta: float = 0.0, reference_step: float = 0.0):
        super().__init__(optimiser, check_every, reference_step)
        self.delta = float(delta)

    def reset(self, theta0: float) -> None:
        self.hist = [float(theta0)] * max(1, self.order - 1)  # [theta_{k-1}, theta_{k-2}, ...]
        self._reset_values(theta0)

    def command(self, state_hist: np.ndarray, k: int):
        g = np.asarray(state_hist, float).ravel()
        theta_hist = np.array(self.hist) + self.delta
        extra = self._values(k)
        theta, info = self.opt.step(g, theta_hist, extra)
        self._advance(k, theta, self.hist[0])
        self._check(k, info["objective"], lambda: self.opt.dense_search(g, theta_hist, extra))
        self.hist = [theta] + self.hist[:-1]
        return theta, None, info


class LatentPolicy(_Optimised):
    """(z_k, theta_k) from :class:`~hoapexp.regen.optimise.latent.Latent3DOptimiser` (F with input z); the
    phase interval as :class:`PhasePolicy`'s; ``curve`` theta -> z gives the history before the first
    step."""

    def __init__(self, optimiser, curve, check_every: int = 0, delta: float = 0.0,
                 reference_step: float = 0.0):
        super().__init__(optimiser, check_every, reference_step)
        self.delta = float(delta)
        self.curve = curve

    def reset(self, theta0: float) -> None:
        z0 = self.curve(np.array([theta0]))[0]
        self.theta = float(theta0)
        self.zhist = [z0] * max(1, self.order - 1)
        self._reset_values(theta0)

    def command(self, state_hist: np.ndarray, k: int):
        g = np.asarray(state_hist, float).ravel()
        zh = np.concatenate(self.zhist)
        theta_prev = self.theta + self.delta
        extra = self._values(k)
        z, theta, info = self.opt.step(g, zh, theta_prev, extra)

        def dense():
            _, th, f = self.opt.dense_search(g, zh, theta_prev, extra)
            return th, f

        self._check(k, info["objective"], dense)
        self._advance(k, float(theta), self.theta)
        self.theta = float(theta)
        self.zhist = [np.asarray(z, float)] + self.zhist[:-1]
        return theta, z, info


def check_summary(checks: list[dict], rel_tol: float = 1e-6) -> dict:
    """How the optimiser's answers compare with the dense grid's on the checked steps."""
    if not checks:
        return {}
    f = np.array([c["objective"] for c in checks], float)
    fd = np.array([c["dense_objective"] for c in checks], float)
    gap = (f - fd) / np.maximum(np.abs(fd), 1e-12)
    return {
        "n_checked": len(checks),
        "matches_dense": float(np.mean(gap <= rel_tol)),
        "worst_rel_gap": float(np.max(gap)),
        "dense_ms_median": float(np.median([c["dense_ms"] for c in checks])),
    }
