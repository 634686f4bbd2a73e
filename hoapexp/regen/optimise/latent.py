"""Per-step latent optimiser, the 3-D extension both papers name as future work.

The decision is the latent point z_t (3,) together with the phase theta_t of the curve point it stays
near, theta_t = theta_{t-1} + eps_theta * s with s in [s_min, 1]::

    min  Gamma(F(state_hist, [z_t, z_{t-1}, ...]))
    s.t. ||z_t - curve(theta_t)||^2 <= tube_radius^2           (curve: the action's CNLPCA decoder)
         q_lower <= q(z_t) <= q_upper                            (q: NLPCA decoder, inverse z-scoring)
         |q(z_t) - q(z_{t-1})| <= joint_step                     (per joint: the joint speed limit)

The last constraint (with ``setup(joint_step=...)``, the robot's joint speed times the control step) keeps
what the robot is sent within what its servos can follow: a faster gait's curve moves some joints faster
than that, so its points are reached only approximately, by new postures off the curve.

Each step evaluates a coarse theta grid: for each theta the point of the segment from z_{t-1} towards
curve(theta) that the joint speed limit lets the robot reach in one step (the curve point itself where it
is reachable; the tube bounds how far from the curve it may be), in one vectorised CasADi call; it seeds one
NLP from the best grid point that respects the constraints, and returns the better of the
two after checking the NLP's answer against the constraints itself. The NLP's variables are the offset
``e`` (3,) and ``s``, with ``z = curve(theta) + tube_radius * e`` and ``||e||^2 <= 1``: the same set as
above, but the tube is a convex constraint and every variable is O(1). A failed or infeasible NLP
falls back to the grid's best (``info['fallback_used']``); ``step`` never raises on solver trouble.

With ``horizon`` H > 1 (beyond the papers) Gamma is summed over F rolled out H steps, as the phase
optimiser's receding-horizon objective: z_t first, then the curve at the action's own phase step with z_t's
offset from the curve held, each prediction fed back as the newest sensory state. The rollout uses F's
dense MX form (one batched rollout for each grid).

History orderings (newest first, as in :mod:`hoapexp.regen.model.rbf`):

- ``state_hist`` (3*order,) = ``[gyro_t (3), gyro_{t-1} (3), ...]`` (with more ``sensors``, ns*order: whole
  sensory states, gyro first; the objective's ``Predicted`` terms weigh the predicted state's
  channels);
- ``z_hist`` (>= max(3, 3*(order-1)),) = ``[z_{t-1} (3), z_{t-2} (3), ...]``: the latent points already
  sent (z_{t-1} is where the joint speed limit is measured from); F gets ``[z_t, z_hist[:3*(order-1)]]``;
  ``theta_prev`` = theta_{t-1}, the interval's left end.
"""

from __future__ import annotations

import logging
import time
from typing import ClassVar

import casadi
import numpy as np

from hoapexp.errors import ConfigError, DataError
from hoapexp.params import Constraint, Number
from hoapexp.regen.model.nlpca import check_params, curve_casadi, curve_numpy, mlp_casadi, n_in, n_out
from hoapexp.regen.optimise.core import COMMON, PREV, SCALE, StepOptimiser, StepParams, grid_info, roll_out
from hoapexp.regen.optimise.nlp import BufferedCall, compiling, jit_options, nlp_solver, parabola

log = logging.getLogger(__name__)
_STALLS = ("Search_Direction_Becomes_Too_Small",)


def _column_max(m):
    """(1, N) the largest entry of each column of a (J, N) CasADi matrix."""
    v = m[0, :]
    for j in range(1, m.shape[0]):
        v = casadi.fmax(v, m[j, :])
    return v


class Latent3DOptimiser(StepOptimiser):
    """Pick (z_t, theta_t) near the action's curve minimising the predicted gyro magnitude (with
    ``horizon`` H > 1, its sum over F rolled out H steps).

    Parameters as :class:`~hoapexp.regen.optimise.phase.PhaseOptimiser` (``terms`` the objective alike),
    plus ``tube_radius`` (latent units)
    and ``feas_tol``: how far past a constraint the NLP's answer may be before it is rejected;
    ``rollout_rate`` (horizon > 1) as the phase optimiser's: the rollout's later steps advance by the
    action's own step ("nominal") or by theta_t's own step ("held", so a long horizon sees where a rate
    leads; the faster gaits of ``walk_opt``, regen.speedup.latent3d). Defaults:
    sqpmethod with an exact Hessian (eigenvalue-clipped) and qpOASES; with qrqp sqpmethod stalled at
    infeasible points on ~8 % of the steps, L-BFGS needs about twice the iterations and IPOPT about three
    times the time (benchmarks/bench_optim.py).
    """

    kind = "latent3d"

    params: ClassVar[dict[str, Constraint]] = {**COMMON, "tube_radius": Number(0),
                                               "feas_tol": Number(0, low_open=True)}

    def __init__(
        self,
        eps_theta: float = 0.1,
        tube_radius: float = 0.1,
        solver: str = "sqpmethod",
        n_grid: int = 16,
        dense_grid: int = 2000,
        compile: bool = False,
        max_iter: int = 50,
        tol: float = 1e-8,
        s_min: float = 1e-6,
        feas_tol: float = 1e-6,
        hessian: str = "exact",
        qpsol: str = "qpoases",
        horizon: int = 1,
        rollout_rate: str = "nominal",
        terms: list | None = None,
    ):
        self._stored(eps_theta=eps_theta, tube_radius=tube_radius, solver=solver, n_grid=n_grid,
                     dense_grid=dense_grid, compile=compile, max_iter=max_iter, tol=tol, s_min=s_min,
                     feas_tol=feas_tol, hessian=hessian, qpsol=qpsol, horizon=horizon,
                     rollout_rate=rollout_rate, terms=terms)
        self.tube_radius = float(self.tube_radius)

    # ------------------------------------------------------------------ construction
    def setup(
        self, model, curve_params, decoder_params, x_mean, x_std, q_lower, q_upper,
        rollout_step: float = float("nan"), history_shift: float = 0.0, joint_step: float | None = None,
        curve_offset=None,
    ) -> Latent3DOptimiser:
        """Build the CasADi objects once.

        model: fitted ``TimeDelayRBF(input="z")``; curve_params: CNLPCA decoder layers, [sin, cos] -> z (3,);
        decoder_params: NLPCA decoder layers, z (3,) -> X (J,) z-scored; x_mean, x_std (J,): the z-scoring;
        q_lower, q_upper (J,): joint limits in the joints' units (q = X * x_std + x_mean); rollout_step: the
        action's own phase step (the rollout's later steps with ``horizon`` H > 1, the phase terms' scale);
        history_shift: the policy's floor delta, theta_prev = theta_{t-1} + delta (the phase terms and
        ``rollout_rate`` "held" need the true step theta_t - theta_{t-1}); joint_step: the largest change
        of a decoded joint from one step to the next (the joint speed limit times the control step, in the
        joints' units; None: no such constraint); curve_offset: a deformation of the curve
        (:class:`~hoapexp.regen.replay.cycle.CycleOffset`, a faster gait's new closed curve: the tube is
        then around the deformed curve), None: the curve as it is.
        """
        if getattr(model, "input", None) != "z":
            raise ConfigError("sensorimotor.input", getattr(model, "input", None),
                              "'z' for the latent3d optimiser")
        self._setup_objective(model, rollout_step, history_shift)
        self._check_networks(curve_params, decoder_params, x_mean, x_std, q_lower, q_upper)
        self.curve_offset_ = curve_offset
        if joint_step is not None and not (np.isfinite(joint_step) and joint_step > 0):
            raise ConfigError("joint_step", joint_step, "None or a positive change per control step")
        self.joint_step_ = None if joint_step is None else float(joint_step)
        self.n_past_ = 3 * (self.order_ - 1)
        # decision x = [e (3), s]: z = curve(theta) + tube_radius * e with ||e|| <= 1 and
        # theta = theta_{t-1} + eps * s. Offsets from the curve keep the tube constraint convex and every
        # variable O(1); with z itself as the variable sqpmethod stalled on half the steps.
        # p: theta'_{t-1}, scale, F's sensory history, its past latent points, z_{t-1}, the terms' values
        self.layout_ = StepParams(self.ns_ * self.order_, self.n_past_, self.n_extra, n_zprev=3)
        x, p, gamma, z, q = self._objective_expr(model)
        self.eval_ = casadi.Function("latent_eval", [x, p], [gamma, z, q])
        # the NLP's answer z alone: eval_'s z without the rollout's Gamma (horizon > 1: F over 5 steps)
        self._z_call = BufferedCall(casadi.Function("latent_z", [x, p], [z]))
        if self.horizon > 1:
            self.grad_ = casadi.Function("latent_grad", [x, p], [casadi.gradient(gamma, x)])
            self._grad_call = BufferedCall(self.grad_)
        self._build_grids(p)
        self.nlp_ = None
        if self.solver != "grid":
            # the decoded joints' rows carry both limits: the joint ranges and, with joint_step, the band
            # q(z_{t-1}) +- joint_step, set per step (:meth:`_bounds`)
            self.lbg_ = np.concatenate([[-np.inf], self.q_lower_])
            self.ubg_ = np.concatenate([[1.0], self.q_upper_])
            zp = casadi.SX.sym("z_prev", 3)
            self._qprev_call = BufferedCall(casadi.Function("q_prev", [zp], [self._q_of(zp)]))
            nlp = {"x": x, "p": p, "f": gamma * p[SCALE], "g": casadi.vertcat(casadi.sumsqr(x[:3]), q)}
            self._nlp_args = (nlp, self.solver, self.compile, self.max_iter, self.tol, self.hessian,
                              self.qpsol)
            self._new_solver()
            self.rebuilds_ = 0
        return self

    def _check_networks(self, curve_params, decoder_params, x_mean, x_std, q_lower, q_upper) -> None:
        self.curve_params_ = check_params(curve_params, "curve params (CNLPCA decoder)")
        self.decoder_params_ = check_params(decoder_params, "decoder params (NLPCA decoder)")
        if n_out(self.curve_params_) != 3 or n_in(self.decoder_params_) != 3:
            raise DataError("latent optimiser", "the curve must give and the decoder take 3-D latent points")
        J = n_out(self.decoder_params_)
        arrs = {}
        for name, v in [("x_mean", x_mean), ("x_std", x_std), ("q_lower", q_lower), ("q_upper", q_upper)]:
            a = np.asarray(v, dtype=float).ravel()
            if a.shape != (J,) or not np.isfinite(a).all():
                raise DataError(name, f"has shape {a.shape} or non-finite values, expected ({J},) finite",
                                "pass one value per decoded joint")
            arrs[name] = a
        if np.any(arrs["q_lower"] > arrs["q_upper"]):
            raise DataError("q_lower/q_upper", "some lower limits exceed their upper limits")
        self.x_mean_, self.x_std_ = arrs["x_mean"], arrs["x_std"]
        self.q_lower_, self.q_upper_ = arrs["q_lower"], arrs["q_upper"]

    def _objective_expr(self, model):
        """(x, p, the objective, z_t, the decoded joints q) as CasADi expressions of the decision x and the
        step's parameters p."""
        if self.horizon > 1:
            # horizon H > 1: F's dense MX form rolled out H steps (see _rollout), one batched rollout for
            # the grids (cheaper a step than the rollout's scalar SX expression)
            self.model_ = model
            x, p = casadi.MX.sym("x", 4), casadi.MX.sym("p", self.layout_.size)
            e, s = x[:3], x[3]
            gamma, z = self._rollout(e, p[PREV] + self.eps_theta * s, p, model.to_casadi(dense=True), 1)
        else:
            x, p = casadi.SX.sym("x", 4), casadi.SX.sym("p", self.layout_.size)
            e, s = x[:3], x[3]
            z = self._curve(p[PREV] + self.eps_theta * s) + self.tube_radius * e
            L = self.layout_
            w = model.to_casadi()(p[L.state], casadi.vertcat(z, p[L.past]))
            gamma = self.objective_.step_cost(0, w)
        gamma = gamma + self._phase_cost(p[PREV] + self.eps_theta * s, p)
        return x, p, gamma, z, self._q_of(z)

    def _curve(self, theta):
        """(3, N) the curve's points (deformed by ``curve_offset``) at a (1, N) row of phases (SX or MX)."""
        c = curve_casadi(self.curve_params_, theta)
        return c if self.curve_offset_ is None else c + self.curve_offset_.casadi(theta)

    def curve_point(self, theta: float) -> np.ndarray:
        """(3,) the curve's point (deformed by ``curve_offset``) at the phase ``theta``."""
        c = curve_numpy(self.curve_params_, theta)[0]
        return c if self.curve_offset_ is None else c + self.curve_offset_.numpy([theta])[0]

    def _q_of(self, z):
        """The decoded joints (J, N) of latent points z (3, N), in the joints' units."""
        n = z.shape[1]
        q = mlp_casadi(self.decoder_params_, z) * casadi.repmat(casadi.DM(self.x_std_), 1, n)
        return q + casadi.repmat(casadi.DM(self.x_mean_), 1, n)

    def _violation(self, q, p):
        """(1, N) the worst excess of decoded joints q (J, N) over their limits and, with ``joint_step``,
        of their change from q(z_{t-1}) over it; 0 where none."""
        n = q.shape[1]
        over = casadi.fmax(q - casadi.repmat(casadi.DM(self.q_upper_), 1, n),
                           casadi.repmat(casadi.DM(self.q_lower_), 1, n) - q)
        if self.joint_step_ is not None:
            dq = q - casadi.repmat(self._q_of(p[self.layout_.z_prev]), 1, n)
            over = casadi.fmax(over, casadi.fabs(dq) - self.joint_step_)
        return casadi.fmax(_column_max(over), 0)

    def _reach(self, theta, p):
        """(3, N) the grid's offsets e for phases theta (1, N): z = curve(theta) + tube_radius * e is the
        point of the segment from z_{t-1} to curve(theta) that a step of the joint speed limit reaches (its
        fraction of the segment from the decoded joints' change at the curve point, corrected once at the
        point it gives), moved into the tube; e = 0 where the curve point is reachable (and always without
        ``joint_step``)."""
        n = theta.shape[1]
        c = self._curve(theta)
        if self.joint_step_ is None or self.tube_radius == 0:
            return casadi.MX.zeros(3, n) if isinstance(c, casadi.MX) else casadi.SX.zeros(3, n)
        zp = casadi.repmat(p[self.layout_.z_prev], 1, n)
        q0 = self._q_of(zp)

        def largest(z):  # (1, N) the largest change of a decoded joint from z_{t-1}
            return casadi.fmax(_column_max(casadi.fabs(self._q_of(z) - q0)), 1e-12)

        alpha = casadi.fmin(1.0, self.joint_step_ / largest(c))
        # the change is not linear in the fraction: once more at the point the first fraction gives
        z1 = zp + casadi.repmat(alpha, 3, 1) * (c - zp)
        alpha = alpha * casadi.fmin(1.0, self.joint_step_ / largest(z1))
        # z = zp + alpha (c - zp), so z - c = (1 - alpha)(zp - c): exactly 0 where alpha is 1
        e = (1.0 - casadi.repmat(alpha, 3, 1)) * (zp - c) / self.tube_radius
        norm = casadi.sqrt(casadi.sum1(e**2))
        return e / casadi.repmat(casadi.fmax(norm, 1.0), 3, 1)

    def _build_grids(self, p) -> None:
        """The grid function (each grid phase's reachable point, :meth:`_reach`: its objective, its worst
        constraint violation and its decision x) and the constraints' check."""
        zq = casadi.SX.sym("z", 3)
        th = casadi.SX.sym("theta")
        zp = casadi.SX.sym("z_prev", 3)
        qz = self._q_of(zq)
        dist = casadi.norm_2(zq - self._curve(th))
        step = casadi.mmax(casadi.fabs(qz - self._q_of(zp)))
        self.check_ = casadi.Function("latent_check", [zq, th, zp], [dist, qz, step])
        self._check_call = BufferedCall(self.check_)
        self.grid_fn_ = self._grid_function(self.grid_s_, "latent_grid", self.compile)
        # the per-step calls go through Function.buffer (BufferedCall): a dict-style call converts each
        # argument and result, about a quarter of a step's time (the same walks to the bit)
        self._grid_call = BufferedCall(self.grid_fn_)
        self._dense_fn = None

    def _new_solver(self) -> None:
        """(Re)build the NLP solver ``nlp_`` and its buffered call."""
        self.nlp_ = nlp_solver("latent_nlp", *self._nlp_args)
        self._nlp_call = BufferedCall(self.nlp_)
        self._nlp_call.args[2][:] = [-1.0] * 3 + [self.s_min]  # lbx, ubx, lbg, ubg: the same every step
        self._nlp_call.args[3][:] = 1.0
        self._nlp_call.args[4][:] = self.lbg_
        self._nlp_call.args[5][:] = self.ubg_
        # args[6], args[7]: lam_x0, lam_g0, zero as a dict-style call leaves them

    def _phase_cost(self, theta, p):
        """The objective's phase terms for a row of candidates theta_t (their per-step values at the end of
        p; 0.0 without any)."""
        if not self.objective_.phase_terms:
            return 0.0
        step = theta - p[PREV] + self.history_shift_  # the true step: p[PREV] is theta_{t-1} + history_shift
        c = self._candidates(theta, step, p, self.layout_.extra_at)
        return self.objective_.phase_cost(c)

    def _rollout(self, e, theta, p, F, n: int):
        """(Gamma summed over F rolled out ``horizon`` steps (1, n), z_t (3, n)) for n candidates: z_t =
        curve(theta_t) + tube_radius * e, then the curve at theta_t + k * rollout_step with the offset e
        held, each prediction fed back as the newest sensory state (the phase optimiser's receding-horizon
        objective); with ``rollout_rate`` "held" at theta_t + k * (theta_t - theta_{t-1}), each candidate's
        own step kept. ``theta`` (1, n), ``e`` (3, 1) or (3, n); F: the model's dense function for n
        columns."""
        L = self.layout_
        off = self.tube_radius * (e if e.shape[1] == n else casadi.repmat(e, 1, n))
        # p[PREV] is theta_{t-1} + history_shift
        step = theta - p[PREV] + self.history_shift_ if self.rollout_rate == "held" else self.rollout_step_
        now = {"th": theta, "zp": casadi.repmat(p[L.past], 1, n), "z": []}

        def inputs(h):
            if h:
                now["zp"] = casadi.vertcat(now["z"][-1], now["zp"])[: self.n_past_, :]
                now["th"] = now["th"] + step
            now["z"].append(self._curve(now["th"]) + off)
            return casadi.vertcat(now["z"][-1], now["zp"]), None

        total, _ = roll_out(lambda g, dg, u, du: (F(g, u), None), casadi.repmat(p[L.state], 1, n), inputs,
                            self.horizon, self.ns_, self.objective_.step_cost)
        return total, now["z"][0]

    def _grid_function(self, s_values: np.ndarray, name: str, compile: bool) -> casadi.Function:
        """p -> (objective (1, n), worst violation (1, n), decision x (4, n)) at the n phases s_values."""
        n = len(s_values)
        p = casadi.MX.sym("p", self.layout_.size)
        sv = casadi.DM(s_values).T
        theta = p[PREV] + self.eps_theta * sv
        e = self._reach(theta, p)
        X = casadi.vertcat(e, sv)
        if self.horizon > 1:  # one batched rollout of the n points
            F_n = self.model_.to_casadi(dense=True, batch=n)
            g, z = self._rollout(e, theta, p, F_n, n)
            g = g + self._phase_cost(theta, p)
        else:
            g, z, _ = self.eval_.map(n)(X, casadi.repmat(p, 1, n))
        v = self._violation(self._q_of(z), p)
        with compiling(compile):
            return casadi.Function(name, [p], [g, v, X], jit_options(compile))

    # ------------------------------------------------------------------ per step
    def _params(self, state_hist, z_hist, theta_prev, extra=None) -> np.ndarray:
        if not hasattr(self, "eval_"):
            raise DataError("Latent3DOptimiser", "is not set up", "call setup(...) first")
        g = np.asarray(state_hist, dtype=float).ravel()
        zh = np.asarray(z_hist, dtype=float).ravel()
        if g.size != self.ns_ * self.order_:
            raise DataError(
                "state_hist", f"has {g.size} values, expected {self.ns_}*order = {self.ns_ * self.order_}"
            )
        # z_{t-1} is needed for F's history (order >= 2) and for the joint speed limit
        need = max(3 if self.joint_step_ is not None else 0, self.n_past_)
        if zh.size < need:
            raise DataError(
                "z_hist",
                f"has {zh.size} values, expected at least {need} (3 per past point: 3*(order-1), and z_t-1 "
                "for the joint speed limit)",
                "pass [z_t-1, z_t-2, ...] flattened",
            )
        z_prev = zh[:3] if zh.size >= 3 else np.zeros(3)
        ex = self._extra(extra)
        return self.layout_.pack(theta_prev, g, zh[: self.n_past_], ex, z_prev)

    def _pick(self, gam: np.ndarray, viol: np.ndarray) -> int:
        """Best grid point: feasible and lowest Gamma, else least violation."""
        gam = np.where(np.isfinite(gam), gam, np.inf)
        feas = viol <= self.feas_tol
        if feas.any():
            return int(np.argmin(np.where(feas, gam, np.inf)))
        return int(np.argmin(np.where(np.isfinite(viol), viol, np.inf)))

    def _point(self, p, x) -> tuple[np.ndarray, float]:
        """(z, theta) of the decision x = [e, s] at the step's parameters p."""
        theta = float(p[PREV] + self.eps_theta * x[3])
        z = self.curve_point(theta) + self.tube_radius * np.asarray(x[:3], float)
        return z, theta

    def dense_search(self, state_hist, z_hist, theta_prev, extra=None) -> tuple[np.ndarray, float, float]:
        """Reference: the best of ``dense_grid`` grid points (each phase's reachable point) -> (z, theta,
        Gamma)."""
        p = self._params(state_hist, z_hist, theta_prev, extra)
        if self._dense_fn is None:
            self._dense_fn = self._grid_function(self.dense_s_, "latent_dense", False)
        gam, viol, X = (np.asarray(a) for a in self._dense_fn(p))
        gam, viol, X = gam.ravel(), viol.ravel(), X.reshape(4, -1)
        k = self._pick(gam, viol)
        z, theta = self._point(p, X[:, k])
        return z, theta, float(gam[k])

    def constraints(self, z: np.ndarray, theta: float, z_prev=None) -> tuple[float, float]:
        """(distance of z to curve(theta), worst violation of the joint limits by decode(z) and, with
        ``joint_step`` and ``z_prev`` given, of the joint speed limit from decode(z_prev); 0 if inside)."""
        zp = np.asarray(z if z_prev is None else z_prev, dtype=float).ravel()
        dist, q, step = self._check_call.call(np.asarray(z, dtype=float).ravel(), float(theta), zp)
        v = max(0.0, np.max(q - self.q_upper_), np.max(self.q_lower_ - q))
        if self.joint_step_ is not None and z_prev is not None:
            v = max(v, float(step[PREV]) - self.joint_step_)
        return float(dist[0]), float(v)

    def _solve(self, p, s0: float, info: dict, e0=(0.0, 0.0, 0.0)):
        """One NLP from the on-curve point s0 -> (ok, x, Gamma, z), the answer checked against the
        constraints; ``info`` gets its status and iterations (added to those of an earlier try)."""
        nlp = self._nlp_call
        xo, f_o, z_o = np.full(4, np.nan), float("nan"), np.full(3, np.nan)
        try:
            self._bounds(p)
            # nlpsol's inputs x0, p (the box and the zero multipliers' start set by _new_solver)
            x, f = nlp.call([*e0, s0], p)[:2]
            st = nlp.stats()
            xo = x.copy()
            xo[3] = min(max(xo[3], self.s_min), 1.0)
            # within the solver's tolerance of the tube: onto it (a wide tube's boundary is missed by
            # tol * radius)
            ne = float(np.linalg.norm(xo[:3]))
            if 1.0 < ne <= 1.0 + max(self.tol, 1e-6):
                xo[:3] /= ne
            f_o = float(f[0]) / p[SCALE]
            th_o = float(p[PREV] + self.eps_theta * xo[3])
            z_o = self._z_call.call(xo, p)[0].copy()
            dist, jv = self.constraints(z_o, th_o, p[self.layout_.z_prev])
            feasible = dist <= self.tube_radius + self.feas_tol and jv <= self.feas_tol
            status = str(st.get("return_status", "unknown"))
            # sqpmethod stops with this when its step is below min_step_size short of tol_du; the
            # point is still a checked-feasible candidate, compared with the grid's best by the caller
            converged = bool(st.get("success", False)) or status in _STALLS
            ok = converged and np.isfinite(f_o) and bool(np.isfinite(xo).all())
            info.update(status=status, n_iter=info.get("n_iter", 0) + int(st.get("iter_count", 0)))
            if ok and not feasible:
                info["status"] += f" but infeasible (tube {dist:.3g}, joints {jv:.3g})"
            ok = ok and feasible
        except Exception as exc:  # noqa: BLE001 - a solver crash must not stop a run
            ok = False
            info["status"] = f"exception: {exc}"
        return ok, xo, f_o, z_o

    def step(self, state_hist, z_hist, theta_prev: float, extra=None) -> tuple[np.ndarray, float, dict]:
        """One control step -> (z_t (3,), theta_t, info); info as the phase optimiser's plus
        ``tube_distance`` and ``joint_violation`` (both of the returned point). ``extra``: the objective's
        per-step values (:attr:`reads`)."""
        t0 = time.perf_counter()
        p = self._params(state_hist, z_hist, theta_prev, extra)
        gam, viol, X = (a.copy() for a in self._grid_call.call(p))
        X = X.reshape(len(gam), 4).T  # CasADi's column-major (4, n)
        k = self._pick(gam, viol)
        x_best = X[:, k].copy()
        z_best, _ = self._point(p, x_best)
        f_best = float(gam[k])
        info = grid_info(f_best, grid_feasible=bool(viol[k] <= self.feas_tol))
        if np.isfinite(f_best) and self.nlp_ is not None:
            z_best, x_best, f_best = self._refine(p, gam, k, z_best, x_best, f_best, info)
        theta = float(p[PREV] + self.eps_theta * x_best[3])
        info["tube_distance"], info["joint_violation"] = self.constraints(
            z_best, theta, p[self.layout_.z_prev])
        info["objective"] = f_best
        self._finish(info, t0, "point")
        return z_best, theta, info

    def _bounds(self, p) -> None:
        """The constraint rows' bounds of this step: the tube, and each decoded joint within its range and,
        with ``joint_step``, within joint_step of its value at z_{t-1} (where the two do not meet, e.g. the
        last point outside a range, the nearest end of the range)."""
        if self.joint_step_ is None:
            return  # the ranges alone: set once by _new_solver
        q0 = self._qprev_call.call(p[self.layout_.z_prev])[0]
        lo = np.maximum(self.q_lower_, q0 - self.joint_step_)
        hi = np.minimum(self.q_upper_, q0 + self.joint_step_)
        lo = np.minimum(lo, self.q_upper_)
        hi = np.maximum(hi, self.q_lower_)
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        self._nlp_call.args[4][1:] = lo
        self._nlp_call.args[5][1:] = hi

    def _refine(self, p, gam, k: int, z_best, x_best: np.ndarray, f_best: float, info: dict):
        """The NLP from the grid's best point ``k`` (once more with a new solver where qpOASES stalled) ->
        the better of it and the grid's (z, x, objective); ``info`` updated."""
        finite = gam[np.isfinite(gam)]
        p[SCALE] = 1.0 / max(float(np.mean(np.abs(finite))), 1e-12)
        s_best = float(x_best[3])
        e0 = tuple(float(v) for v in x_best[:3])
        if self.horizon > 1 and not np.any(x_best[:3]):
            e0 = self._boundary_start(p, s_best)
        ok, xo, f_o, z_o = self._solve(p, s_best, info, e0)
        stuck = not ok or f_o >= f_best * (1.0 - 1e-6)
        stalled = info["status"].startswith(_STALLS)  # also "... but infeasible"
        if stalled and stuck and info["grid_feasible"] and self.qpsol == "qpoases":
            ok, xo, f_o, z_o = self._again(p, gam, k, s_best, info, ok, xo, f_o, z_o)
        info.update(success=ok, fallback_used=not ok)
        if ok and (f_o < f_best or not info["grid_feasible"]):
            z_best, x_best, f_best, info["source"] = z_o, xo, f_o, "nlp"
        return z_best, x_best, f_best

    def _boundary_start(self, p, s0: float) -> tuple[float, float, float]:
        """The NLP's start from a reachable curve point: through the rollout the objective is nearly linear
        in the offset e (curvature about 1e-4 against 0.3 in s, objective scaled to O(1)), so e starts on
        the tube's boundary against its gradient, where the linearised problem has its best point (L-BFGS:
        8 -> 5 iterations a step); halved while that start breaks the joint speed limit (at most 4 times,
        else the curve point itself)."""
        ge = self._grad_call.call([0.0, 0.0, 0.0, s0], p)[0][:3].copy()
        if not np.linalg.norm(ge) > 0:
            return (0.0, 0.0, 0.0)
        e0 = -ge / np.linalg.norm(ge)
        if self.joint_step_ is None:
            return tuple(e0)
        zp = p[self.layout_.z_prev]
        for _ in range(5):
            z, theta = self._point(p, [*e0, s0])
            if self.constraints(z, theta, zp)[1] <= self.feas_tol:
                return tuple(e0)
            e0 = 0.5 * e0
        return (0.0, 0.0, 0.0)

    def _again(self, p, gam, k: int, s_best: float, info: dict, ok, xo, f_o, z_o):
        """Stalled where it started (or at a point outside the tube). qpOASES hot-starts each QP from its
        previous one, and after a QP it failed ("Abnormal termination due to TQ factorisation") every later
        hot start fails ("Unable to perform homotopy as previous QP is not solved"): each later step stalled
        where it started. So: a new solver (about 0.1 s; a few times a walk), and this step once more from
        the vertex of the grid's parabola around its best point -> the better answer."""
        self._new_solver()
        self.rebuilds_ += 1
        fit = parabola(self.grid_s_, gam, k)
        last = len(self.grid_s_) - 1
        # without a convex parabola: halfway to the neighbour (the lower one inside the grid)
        j = 1 if k == 0 else k - 1 if k == last or gam[k - 1] < gam[k + 1] else k + 1
        s_again = fit[0] if fit is not None else 0.5 * (s_best + float(self.grid_s_[j]))
        first = info["status"]
        ok2, xo2, f_o2, z_o2 = self._solve(p, s_again, info)
        info["status"] = f"{first}; new solver, again from s={s_again:.4g}: {info['status']}"
        if ok2 and (not ok or f_o2 < f_o):
            xo, f_o, z_o = xo2, f_o2, z_o2
        return ok or ok2, xo, f_o, z_o
