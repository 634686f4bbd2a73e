"""A reference phase controller with a perfect predictor: it looks ahead in a copy of the MuJoCo state.

This is not one of the learned controllers and nothing in ``walk_opt`` uses it. It answers a question the
learned ones cannot: *how far can choosing the phase alone lower the gyro on this walk, if the prediction
were exact?* Each control step, every candidate phase step ``c`` in ``n_candidates`` even values of
[lo, hi] x the nominal step is simulated ``horizon`` control steps ahead on a scratch copy of the simulator's
state (the same command ramp and joint-speed limit as
:func:`~hoapexp.regen.control.execute.run_policy`, the later
steps at the nominal rate), scored by sum_h Gamma(gyro_{t+h}) with Gamma = lx w_x^2 + ly w_y^2 + lz w_z^2,
and the best candidate is sent. ``horizon=1`` is the papers' one-step objective (Eq 9) with F replaced by
the simulator itself.

Because MuJoCo is deterministic, the gyro it predicts for the chosen candidate one step ahead is exactly
the gyro the run then records (``predicted_``; tested). Cost: ``n_candidates * horizon`` control steps of
physics per step (5 x 10 at 10 ms: about 4 s of computing per second walked on one core).

With ``lag_cost`` > 0 each candidate also pays ``lag_cost * ((theta_ref - theta) / (lag_steps * step))^2``,
theta_ref the plain replay's phase at this step: the lag cost of the phase optimiser
(:mod:`hoapexp.regen.objective.terms`), so that the two can be compared with the same objective.

With ``tube_radius`` r > 0 it is the same reference for the 3-D latent optimiser: the candidates are also
moved off the curve, z = curve(theta) + o, with o one of {0, +-r e_x, +-r e_y, +-r e_z} added to
``offset_decay`` times the last step's offset and kept inside the tube |o| <= r (the same offset over the
horizon): 7 x ``n_candidates`` candidates a step, a coarse search rather than an exhaustive one.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.regen.control.execute import Policy, substep_targets
from hoapexp.regen.objective.terms import check_steps, step_weights


class SimulatorLookahead(Policy):
    """Pick each step's phase by simulating the candidates ahead (see the module docstring).

    Parameters: ``sim`` the :class:`~hoapexp.sim.simulator.Simulator` the run executes on; ``replay`` the
    :class:`~hoapexp.regen.replay.action.ActionReplay`; ``step`` the nominal phase step per control step
    (rad);
    ``lo``, ``hi`` the candidate steps as fractions of it; ``n_candidates``; ``horizon`` control steps;
    ``lambdas``; ``lambda_steps`` per weight the first so many steps it counts on (None: all ``horizon``,
    as a Predicted term's ``steps``); ``control_dt`` and ``max_joint_speed`` as in
    :func:`~hoapexp.regen.control.execute.run_policy`.
    """

    def __init__(
        self,
        sim,
        replay,
        step: float,
        lo: float = 0.8,
        hi: float = 1.2,
        n_candidates: int = 5,
        horizon: int = 10,
        lambdas=(1.0, 1.0, 1.0),
        control_dt: float = 0.01,
        max_joint_speed: float | None = None,
        tube_radius: float = 0.0,
        offset_decay: float = 0.5,
        lag_cost: float = 0.0,
        lag_steps: float = 10.0,
        lambda_steps=None,
    ):
        if not step > 0:
            raise ConfigError("lookahead.step", step, "a positive phase step")
        if not 0 < lo <= hi:
            raise ConfigError("lookahead.lo/hi", (lo, hi), "0 < lo <= hi")
        if not (isinstance(n_candidates, int) and n_candidates >= 1):
            raise ConfigError("lookahead.n_candidates", n_candidates, "an integer >= 1")
        if not (isinstance(horizon, int) and horizon >= 1):
            raise ConfigError("lookahead.horizon", horizon, "an integer >= 1")
        lam = np.asarray(lambdas, float)
        if lam.shape != (3,) or not (np.isfinite(lam).all() and (lam >= 0).all()):
            raise ConfigError("lookahead.lambdas", lambdas, "three numbers >= 0")
        if not (np.isfinite(tube_radius) and tube_radius >= 0):
            raise ConfigError("lookahead.tube_radius", tube_radius, "a number >= 0 (0: on the curve)")
        if not 0 <= offset_decay <= 1:
            raise ConfigError("lookahead.offset_decay", offset_decay, "in [0, 1]")
        if not (np.isfinite(lag_cost) and lag_cost >= 0 and np.isfinite(lag_steps) and lag_steps > 0):
            raise ConfigError("lookahead.lag_cost/lag_steps", (lag_cost, lag_steps),
                              "lag_cost >= 0, lag_steps > 0")
        self.lag_cost, self.lag_steps = float(lag_cost), float(lag_steps)
        self.tube_radius, self.offset_decay = float(tube_radius), float(offset_decay)
        base = [np.zeros(3)]
        if tube_radius > 0:
            base += [sign * tube_radius * e for e in np.eye(3) for sign in (-1.0, 1.0)]
        self._offsets = np.array(base)
        self.sim, self.replay = sim, replay
        self.step, self.horizon, self.lambdas = float(step), horizon, lam
        # each step's weights: a weight set to 0 after its lambda_steps
        steps = check_steps(lambda_steps, 3, horizon, "lookahead.lambda_steps")
        self._lam_rows = step_weights(lam, steps, horizon)
        self.candidates = np.linspace(lo, hi, n_candidates) * self.step
        self.n_sub = int(round(control_dt / sim.sim_dt))
        speed = sim.robot.spec.max_joint_speed if max_joint_speed is None else max_joint_speed
        self.vmax = speed * sim.sim_dt

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)
        self.ref = float(theta0)  # the plain replay's phase
        # run_policy's last command before the walk: the recorded setting-off's last, else the curve's
        # point at theta0 (the blend's end)
        lead = self.replay.lead_in
        self.prev = lead[-1].copy() if lead is not None and len(lead) else \
            self.replay.targets_from_theta([self.theta])[0]
        self._scratch = mujoco.MjData(self.sim.model)
        self.offset = np.zeros(3)
        self.predicted_: list[np.ndarray] = []
        self.chosen_: list[float] = []
        self.offsets_: list[np.ndarray] = []

    def _score(self, targets: np.ndarray) -> tuple[float, np.ndarray]:
        """Simulate (H, 25) commands from the simulator's current state -> (cost, first step's gyro)."""
        sim, d, m = self.sim, self._scratch, self.sim.model
        mujoco.mj_copyData(d, m, sim.data)
        act, gs = sim._act, sim._gyro
        applied, prev, cost, first = d.ctrl[act].copy(), self.prev, 0.0, None
        for lam, cmd in zip(self._lam_rows, targets, strict=True):
            sub = substep_targets(prev, cmd, applied, self.n_sub, self.vmax)
            for target in sub:
                d.ctrl[act] = target
                mujoco.mj_step2(m, d)
                mujoco.mj_step1(m, d)
            prev, applied = cmd, sub[-1]
            w = d.sensordata[gs]
            first = w.copy() if first is None else first
            cost += float(lam @ (w * w))
        return cost, first

    def _candidate_offsets(self) -> np.ndarray:
        o = self.offset_decay * self.offset[None, :] + self._offsets
        n = np.linalg.norm(o, axis=1, keepdims=True)
        r = self.tube_radius
        return np.where(n > r, o * (r / np.maximum(n, 1e-300)), o) if r > 0 else np.zeros((1, 3))

    def command(self, state_hist: np.ndarray, k: int):
        t0 = time.perf_counter()
        H, S = self.horizon, len(self.candidates)
        offs = self._candidate_offsets()
        # candidate step c now, then the nominal step; each with each offset: thetas (S, H), z (S*O, H, 3)
        thetas = self.theta + self.candidates[:, None] + self.step * np.arange(H)[None, :]
        z = self.replay.z_of_theta(thetas.ravel()).reshape(S, 1, H, 3) + offs[None, :, None, :]
        targets = self.replay.targets_from_z(z.reshape(-1, 3)).reshape(S * len(offs), H, -1)
        scored = [self._score(t) for t in targets]
        self.ref += self.step
        lag = (self.ref - (self.theta + self.candidates)) / (self.lag_steps * self.step)  # (S,)
        costs = np.array([c for c, _ in scored]) + self.lag_cost * np.repeat(lag**2, len(offs))
        best = int(np.argmin(costs))
        i_step, i_off = divmod(best, len(offs))
        self.theta += float(self.candidates[i_step])
        self.offset = offs[i_off].copy()
        self.prev = targets[best, 0]
        self.predicted_.append(scored[best][1])
        self.chosen_.append(float(self.candidates[i_step] / self.step))
        self.offsets_.append(self.offset.copy())
        info = {"solve_time_s": time.perf_counter() - t0, "objective": float(costs[best]),
                "status": "lookahead"}
        z_cmd = None if self.tube_radius == 0 else z[i_step, i_off, 0].copy()
        return self.theta, z_cmd, info
