"""Per-step phase optimiser (paper 1 Eqs 9-11): the best theta_t in (theta_{t-1}, theta_{t-1} + eps_theta].

Gamma(theta_t) = lx w_x^2 + ly w_y^2 + lz w_z^2 of ``w = F(state_hist, [theta_t, theta_{t-1}, ...])`` (the
objective's terms, :mod:`hoapexp.regen.objective`; the papers' Gamma by default). Gamma is not convex in
theta, so each step (the core of :mod:`hoapexp.regen.optimise.core`) first evaluates it on a coarse grid
over the interval (one vectorised CasADi call, ``F.map``), then solves one small bounded NLP in the scaled
variable
``s = (theta_t - theta_{t-1}) / eps_theta`` in [s_min, 1], started at the vertex of the parabola through
the grid's best point and its neighbours, with the objective divided by that parabola's curvature (so
that sqpmethod's first quasi-Newton step is about a Newton step, and ``tol`` bounds about the last step
in s), and returns the better of the two. If the NLP fails the grid's best is returned and
``info['fallback_used']`` says so; ``step`` never raises on solver trouble.

History orderings (newest first, as in :mod:`hoapexp.regen.model.rbf`):

- ``state_hist`` (3*order,) = ``[gyro_t (3), gyro_{t-1} (3), ...]``: the latest reading first (with more
  ``sensors``, ns*order: whole sensory states, gyro first; the objective's ``Predicted`` terms weigh the
  predicted state's channels, and a horizon rollout feeds the whole predicted state back);
- ``theta_hist`` (>= max(1, order-1),) = ``[theta_{t-1}, theta_{t-2}, ...]``: the phases already sent;
  ``theta_hist[0]`` is the interval's left end; F gets ``[theta_t, theta_hist[0], ..., theta_hist[order-2]]``.
"""

from __future__ import annotations

import logging
import time
from typing import ClassVar

import casadi
import numpy as np

from hoapexp.errors import ConfigError, DataError
from hoapexp.params import Constraint, Flag, Number
from hoapexp.regen.optimise.core import COMMON, PREV, SCALE, StepOptimiser, StepParams, grid_info, roll_out
from hoapexp.regen.optimise.nlp import (
    BufferedCall,
    compiling,
    forward_jac_fg,
    jit_options,
    nlp_solver,
    parabola,
)

log = logging.getLogger(__name__)


def discrete_minima(values: np.ndarray, n: int) -> np.ndarray:
    """Indices of the ``n`` lowest discrete local minima of a 1-D array (ends count), best first."""
    v = np.where(np.isfinite(values), values, np.inf)
    left = np.concatenate([[np.inf], v[:-1]])
    right = np.concatenate([v[1:], [np.inf]])
    idx = np.flatnonzero((v <= left) & (v <= right) & np.isfinite(v))
    return idx[np.argsort(v[idx])][:n]


class PhaseOptimiser(StepOptimiser):
    """Pick theta_t in (theta_{t-1}, theta_{t-1} + eps_theta] minimising the objective on F's prediction.

    Parameters: ``eps_theta`` in (0, 2 pi); ``solver`` "sqpmethod", "ipopt" or "grid" (coarse grid only);
    ``n_grid``: the coarse grid is ``theta_{t-1} + eps * s`` for s in {s_min, 1/n_grid, 2/n_grid, ..., 1};
    ``dense_grid`` points of :meth:`dense_search` (checks only); ``compile`` JIT-compiles the grid function
    and the NLP with gcc; ``n_starts`` NLPs, started from the best discrete local minima of the grid;
    ``max_iter``, ``tol`` of the NLP; ``s_min`` the smallest step as a fraction of eps_theta (the interval
    is open on the left); ``hessian`` and ``qpsol`` of sqpmethod ("limited-memory" or "exact"; "qrqp" or
    "qpoases": qpOASES stalled on most steps of this 1-variable NLP, whose optimum often sits on a bound);
    ``horizon`` control steps F is rolled out over (1: the papers' one-step Gamma); ``dense_rollout``
    (horizon > 1): build that rollout from F's dense MX form (matrix products, the grids one batched
    rollout) rather than its scalar SX expression, about ten times faster (False is kept as the reference
    of ``benchmarks/bench_optim.py --horizon``); ``rollout_rate`` (horizon > 1): how the rollout's later
    steps advance, "nominal" (by ``rollout_step``, the gait's own step, whatever theta_t was) or "held" (by
    theta_t's own step theta_t - theta_{t-1}: each candidate is scored as that rate kept for the whole
    horizon, so a long horizon sees where a rate leads, e.g. a gait too fast to walk); ``terms``: the
    objective (:mod:`hoapexp.regen.objective`; None: the papers' Gamma, weights 1 on the predicted gyro).
    """

    kind = "phase"
    params: ClassVar[dict[str, Constraint]] = {**COMMON, "n_starts": Number(1, integer=True),
                                               "dense_rollout": Flag()}

    def __init__(
        self,
        eps_theta: float = 0.1,
        solver: str = "sqpmethod",
        n_grid: int = 16,
        dense_grid: int = 2000,
        compile: bool = False,
        n_starts: int = 1,
        max_iter: int = 30,
        tol: float = 1e-8,
        s_min: float = 1e-6,
        hessian: str = "limited-memory",
        qpsol: str = "qrqp",
        horizon: int = 1,
        dense_rollout: bool = True,
        rollout_rate: str = "nominal",
        terms: list | None = None,
    ):
        self._stored(eps_theta=eps_theta, solver=solver, n_grid=n_grid, dense_grid=dense_grid,
                     compile=compile, n_starts=n_starts, max_iter=max_iter, tol=tol, s_min=s_min,
                     hessian=hessian, qpsol=qpsol, horizon=horizon, dense_rollout=dense_rollout,
                     rollout_rate=rollout_rate, terms=terms)

    # ------------------------------------------------------------------ construction
    def setup(self, model, rollout_step: float | None = None, history_shift: float = 0.0, joints=None,
              joint_step: float | None = None) -> PhaseOptimiser:
        """Build the CasADi objects once for a fitted ``TimeDelayRBF(input="theta")`` (or any object with
        ``order``, ``input`` and ``to_casadi()`` of the same signature). Resets the per-step records.

        ``rollout_step``: the gait's nominal phase step (the rollout's later steps with ``horizon`` > 1, and
        the phase terms' scale); ``history_shift``: the offset the past phases given to the model carry,
        which the model takes off again (the policy's floor delta of
        :class:`~hoapexp.regen.control.optimised.ShiftedPhaseModel`; 0 for a plain F). ``joints`` (theta
        (1, N) CasADi row -> (J, N) the decoded joint targets) and ``joint_step`` (their largest change per
        control step): the interval is cut where a step of theta would move a joint farther than that, so
        that the robot is sent what it can follow (None: no cut)."""
        if getattr(model, "input", None) != "theta":
            raise ConfigError("sensorimotor.input", getattr(model, "input", None),
                              "'theta' for the phase optimiser")
        n_past = max(1, int(model.order) - 1)
        # theta_{t-2} is in p where F's order keeps it: the last step needs no per-step value then
        self._setup_objective(model, rollout_step, history_shift, ("prev_step",) if n_past >= 2 else ())
        # a rollout calls F H times: its dense MX form keeps the objective a few matrix products per call
        # (the scalar SX form inlines K * D nodes per call); one step keeps the SX form, which is faster there
        dense = self.horizon > 1 and self.dense_rollout
        # the models rolled out in the dense form (None: the SX form): an ensemble's members each on its
        # own, the costs averaged; _grid_function builds their batched twins
        self.rollout_models_ = None
        if dense:
            self.rollout_models_ = model.member_models() if hasattr(model, "member_models") else [model]
            fs = [m.to_casadi(dense=True) for m in self.rollout_models_]
            self.F_ = fs if len(fs) > 1 else fs[0]
        else:
            self.F_ = model.to_casadi()
        self.n_past_ = n_past
        if (joints is None) != (joint_step is None) or (
                joint_step is not None and not (np.isfinite(joint_step) and joint_step > 0)):
            raise ConfigError("joint_step", joint_step, "None, or a positive change per control step with "
                              "the joints' decoder")
        self.joints_, self.joint_step_ = joints, None if joint_step is None else float(joint_step)
        # p: theta'_{t-1}, scale, F's sensory history, its past phases, the terms' values
        self.layout_ = StepParams(self.ns_ * self.order_, self.n_past_, self.n_extra)
        sym = casadi.MX if dense else casadi.SX
        s = sym.sym("s")
        p = sym.sym("p", self.layout_.size)
        gamma = self._gamma_expr(s, p)
        self.gamma_ = casadi.Function("gamma", [s, p], [gamma])
        self.grid_fn_ = self._grid_function(self.grid_s_, "grid", self.compile)
        self._grid_call = BufferedCall(self.grid_fn_)
        self._dense_fn = None  # built on first dense_search: only checks and benchmarks need it
        self.nlp_ = None
        if self.solver != "grid":
            self._build_nlp(s, p, gamma, sym, dense)
        return self

    def _build_nlp(self, s, p, gamma, sym, dense: bool) -> None:
        nlp = {"x": s, "p": p, "f": gamma * p[SCALE]}
        jac_fg = None
        if self._dummy_row():
            # g = s repeats the box as a constraint: CasADi 3.8's qrqp corrupted the heap (glibc abort)
            # on this 1-variable NLP without a constraint row; with one it ran clean under MALLOC_CHECK_
            nlp["g"] = s
        if self.solver == "sqpmethod":
            df = None
            if dense:  # the rollout's derivative written out (one product per F call), see _rollout
                J = [m.to_casadi_jvp() for m in self.rollout_models_]
                dr = self._rollout(s, p, self.F_, J if len(J) > 1 else J[0])[1]
                extra = self._phase_cost(s, p)
                d_extra = 0.0
                if isinstance(extra, casadi.MX):
                    d_extra = casadi.jtimes(extra, s, casadi.MX(1), False)
                df = (dr + d_extra) * p[SCALE]
            jac_fg = forward_jac_fg(s, p, nlp["f"], nlp.get("g", sym(0, 1)), self.compile, df)
        self.nlp_ = nlp_solver("phase_nlp", nlp, self.solver, self.compile, self.max_iter, self.tol,
                               self.hessian, self.qpsol, jac_fg)
        self._nlp_call = BufferedCall(self.nlp_)

    def _dummy_row(self) -> bool:
        return self.solver == "sqpmethod" and self.qpsol == "qrqp"

    def _gamma_expr(self, s, p, F=None):
        """The objective at theta_t = p[PREV] + eps s: the Predicted terms on F's prediction (with ``horizon``
        H > 1 summed over F rolled out H steps, theta advancing by ``rollout_step`` after theta_t and each
        predicted state fed back; with ``rollout_rate`` "held" by theta_t's own step instead, history_shift
        counted back in), plus the phase terms. ``s`` may be a row of N values, with ``F`` a model function
        taking N columns: the result is then the (1, N) row."""
        return self._rollout(s, p, F or self.F_)[0] + self._phase_cost(s, p)

    def _phase_cost(self, s, p):
        """The objective's phase terms (functions of s and p only; 0.0 without any)."""
        if not self.objective_.phase_terms:
            return 0.0
        own = {}
        if self.n_past_ >= 2:
            i = self.layout_.past_at  # theta_{t-1} + delta, then theta_{t-2} + delta, in p
            own["prev_step"] = p[i] - p[i + 1]
        step = self.history_shift_ + self.eps_theta * s  # the true step theta_t - theta_{t-1}
        c = self._candidates(p[PREV] + self.eps_theta * s, step, p, self.layout_.extra_at, own)
        return self.objective_.phase_cost(c)

    def _rollout(self, s, p, F, J=None):
        """(the rollout's Gamma, its derivative in s or None): the derivative needs ``J``, the models'
        forward-derivative functions (``to_casadi_jvp``), one per function of ``F``. A list of models is
        rolled out one by one and the costs averaged."""
        if isinstance(F, list):
            parts = [self._rollout(s, p, f, j) for f, j in zip(F, J or [None] * len(F), strict=True)]
            total = sum(a for a, _ in parts) / len(parts)
            return total, (None if J is None else sum(b for _, b in parts) / len(parts))
        o, n = self.order_, s.shape[1]
        eps = self.eps_theta
        # tangents along s: theta_t moves by eps, the histories given in p not at all
        now = {"th": p[PREV] + eps * s, "d_th": casadi.DM.ones(1, n) * eps}
        past = casadi.repmat(p[self.layout_.past_first(o - 1)], 1, n)
        now["past"] = [past[i, :] for i in range(o - 1)]
        now["d_past"] = [casadi.DM.zeros(1, n)] * (o - 1)
        # the model's past phases carry history_shift; the rollout's own past phases get it added. The
        # true step theta_t - theta_{t-1}: p[PREV] is theta_{t-1} + shift
        shift = self.history_shift_
        held = self.rollout_rate == "held"
        step = eps * s + shift if held else self.rollout_step_
        d_step = now["d_th"] if held else 0.0

        def inputs(h):
            if h:
                now["past"] = ([now["th"] + shift] + now["past"])[: o - 1]
                now["d_past"] = ([now["d_th"]] + now["d_past"])[: o - 1]
                now["th"], now["d_th"] = now["th"] + step, now["d_th"] + d_step
            return [now["th"], *now["past"]], [now["d_th"], *now["d_past"]]

        def call(g, dg, u, du):
            if J is None:
                return F(g, casadi.vertcat(*u)), None
            return J(g, casadi.vertcat(*u), dg, casadi.vertcat(*du))

        tangent = None if J is None else self.objective_.step_cost_tangent
        return roll_out(call, casadi.repmat(p[self.layout_.state], 1, n), inputs, self.horizon, self.ns_,
                        self.objective_.step_cost, tangent, casadi.DM.zeros(self.ns_ * o, n))

    def _grid_function(self, s_values: np.ndarray, name: str, compile: bool) -> casadi.Function:
        """p -> (the objective (1, n) at the n phases s_values, the worst joint's change from theta_{t-1}'s
        targets less joint_step (1, n): a step is followable where it is <= 0; -1 without a cut)."""
        n = len(s_values)
        p = casadi.MX.sym("p", self.gamma_.size1_in(1))
        if self.rollout_models_ is not None:  # one batched rollout of all n phases (matrix products)
            F_n = [m.to_casadi(dense=True, batch=n) for m in self.rollout_models_]
            vals = self._gamma_expr(casadi.DM(s_values).T, p, F_n)
        else:
            vals = self.gamma_.map(n)(casadi.DM(s_values).T, casadi.repmat(p, 1, n))
        over = -casadi.DM.ones(1, n)
        if self.joint_step_ is not None:
            theta = p[PREV] + self.eps_theta * casadi.DM(s_values).T
            prev = self.joints_(p[PREV] - self.history_shift_)  # the true theta_{t-1}
            dq = casadi.fabs(self.joints_(theta) - casadi.repmat(prev, 1, n))
            over = dq[0, :]
            for j in range(1, dq.shape[0]):
                over = casadi.fmax(over, dq[j, :])
            over = over - self.joint_step_
        with compiling(compile):
            return casadi.Function(name, [p], [vals, over], jit_options(compile))

    def _followable(self, vals: np.ndarray, over: np.ndarray) -> tuple[np.ndarray, float]:
        """(the grid's objective with unfollowable steps at inf, the largest followable s: the first grid
        step over the limit, interpolated back to where the limit is crossed; 1 where none is over)."""
        bad = np.flatnonzero(over > 0)
        if bad.size == 0:
            return vals, 1.0
        j = int(bad[0])
        if j == 0:
            return np.where(np.arange(len(vals)) == 0, vals, np.inf), float(self.grid_s_[0])
        s0, s1, o0, o1 = self.grid_s_[j - 1], self.grid_s_[j], over[j - 1], over[j]
        s_max = float(s0 + (s1 - s0) * (-o0) / max(o1 - o0, 1e-300))
        return np.where(np.arange(len(vals)) < j, vals, np.inf), s_max

    # ------------------------------------------------------------------ per step
    def _params(self, state_hist: np.ndarray, theta_hist: np.ndarray, extra=None) -> np.ndarray:
        if not hasattr(self, "gamma_"):
            raise DataError("PhaseOptimiser", "is not set up", "call setup(model) first")
        g = np.asarray(state_hist, dtype=float).ravel()
        th = np.asarray(theta_hist, dtype=float).ravel()
        if g.size != self.ns_ * self.order_:
            raise DataError(
                "state_hist",
                f"has {g.size} values, expected {self.ns_}*order = {self.ns_ * self.order_}",
                "pass [state_t, state_t-1, ...] flattened (the model's sensors, gyro first)",
            )
        if th.size < self.n_past_:
            raise DataError(
                "theta_hist",
                f"has {th.size} values, expected at least {self.n_past_}",
                "pass [theta_t-1, theta_t-2, ...]",
            )
        ex = self._extra(extra)
        return self.layout_.pack(th[0], g, th[: self.n_past_], ex)

    def objective(self, state_hist: np.ndarray, theta_hist: np.ndarray, theta: np.ndarray, extra=None
                  ) -> np.ndarray:
        """Gamma at phases ``theta`` (N,) for one step's histories -> (N,)."""
        p = self._params(state_hist, theta_hist, extra)
        s = (np.atleast_1d(np.asarray(theta, dtype=float)) - p[PREV]) / self.eps_theta
        return np.asarray(self.gamma_.map(len(s))(s[None, :], np.tile(p[:, None], (1, len(s))))).ravel()

    def dense_search(self, state_hist: np.ndarray, theta_hist: np.ndarray, extra=None) -> tuple[float, float]:
        """Reference: the best of ``dense_grid`` evenly spaced phases of the interval -> (theta, Gamma)."""
        p = self._params(state_hist, theta_hist, extra)
        if self._dense_fn is None:
            self._dense_fn = self._grid_function(self.dense_s_, "dense", False)
        vals, over = (np.asarray(a).ravel() for a in self._dense_fn(p))
        vals = np.where(np.isfinite(vals) & (over <= 0), vals, np.inf)
        k = int(np.argmin(vals))
        return float(p[PREV] + self.eps_theta * self.dense_s_[k]), float(vals[k])

    def step(self, state_hist: np.ndarray, theta_hist: np.ndarray, extra=None) -> tuple[float, dict]:
        """One control step -> (theta_t, info). ``extra``: the objective's per-step values (:attr:`reads`;
        none for the papers' Gamma).

        info: ``solve_time_s`` (grid + NLP), ``status`` (solver's return status, "grid" or the exception),
        ``success``, ``fallback_used``, ``n_iter``, ``objective`` (Gamma at theta_t), ``grid_objective``,
        ``source`` ("nlp" or "grid").
        """
        t0 = time.perf_counter()
        p = self._params(state_hist, theta_hist, extra)
        vals, over = (a.copy() for a in self._grid_call.call(p))
        vals, self._s_max = self._followable(vals, over)
        starts = discrete_minima(vals, self.n_starts)
        if len(starts) == 0:  # F is NaN/inf on the whole grid: take the full step, say so
            best_s, best_f = 1.0, float("nan")
        else:
            best_s, best_f = float(self.grid_s_[starts[0]]), float(vals[starts[0]])
        info = grid_info(best_f)
        if len(starts) and self.nlp_ is not None:
            self._solve(p, vals, starts, best_s, best_f, info)
            best_s, best_f = info.pop("_s"), info.pop("_f")
        theta = float(p[PREV] + self.eps_theta * best_s)
        info["objective"] = best_f
        self._finish(info, t0, "theta")
        return theta, info

    def _start(self, vals: np.ndarray, k: int, scale: float) -> tuple[float, float]:
        """The NLP's start and objective scale from grid point ``k``: the vertex of the parabola through
        it and its two neighbours, and 1 / that parabola's curvature, so that the first quasi-Newton
        step, whose Hessian starts as the identity, is about a Newton step. Where the parabola is not
        convex (or ``k`` is an end of the grid): the grid point and ``scale``."""
        fit = parabola(self.grid_s_, vals, k)
        if fit is None:
            return float(self.grid_s_[k]), scale
        return fit[0], float(np.clip(1.0 / fit[1], 1e-4 * scale, 1e4 * scale))

    def _solve(self, p, vals, starts, best_s, best_f, info) -> None:
        """Run the NLP from each start; keep the best of grid and NLP in info['_s'], info['_f']."""
        finite = vals[np.isfinite(vals)]
        scale0 = 1.0 / max(float(np.mean(np.abs(finite))) if finite.size else 1.0, 1e-12)
        p = p.copy()
        ok_any, statuses, iters = False, [], 0
        for k in starts:
            try:
                x0, scale = self._start(vals, int(k), scale0)
                p[SCALE] = scale
                # nlpsol's inputs: x0, p, lbx, ubx, lbg, ubg (the dummy row's, if any), lam_x0, lam_g0
                hi = self._s_max
                x0 = min(x0, hi)
                x, f = self._nlp_call.call(x0, p, self.s_min, hi, self.s_min, hi, 0.0, 0.0)[:2]
                st = self._nlp_call.stats()
                s_opt = float(np.clip(x[0], self.s_min, hi))
                f_opt = float(f[0]) / scale
                ok = bool(st.get("success", False)) and np.isfinite(f_opt)
                statuses.append(str(st.get("return_status", "unknown")))
                iters += int(st.get("iter_count", 0))
            except Exception as exc:  # noqa: BLE001 - a solver crash must not stop a run
                ok, s_opt, f_opt = False, best_s, float("nan")
                statuses.append(f"exception: {exc}")
            ok_any = ok_any or bool(ok)
            if ok and f_opt < best_f:
                best_s, best_f = s_opt, f_opt
                info["source"] = "nlp"
        info.update(
            status=statuses[0] if len(statuses) == 1 else ";".join(statuses),
            success=ok_any,
            fallback_used=not ok_any,
            n_iter=iters,
            _s=best_s,
            _f=best_f,
        )
