"""Time-delay radial-basis-function sensorimotor model (paper 1 Eq 9), with an exact CasADi twin.

The model predicts the next gyro reading from the last ``order`` gyro readings and motor commands::

    gyro_{t+1} = F(gyro_t, ..., gyro_{t-order+1}, u_t, ..., u_{t-order+1})

where ``u`` is either the phase ``theta`` (entered as ``(cos theta, sin theta)`` so that F is continuous
across 2 pi and theta may grow without wrapping) or the 3-D latent point ``z``.

History vectors are always ordered **newest first**, flattened sample by sample:

- ``state_hist`` (3 * order,) = ``[gx_t, gy_t, gz_t, gx_{t-1}, gy_{t-1}, gz_{t-1}, ...]`` (the gyro alone)
- ``u_hist`` for ``input="theta"``: (order,) = ``[theta_t, theta_{t-1}, ...]`` (raw angles, radians)
- ``u_hist`` for ``input="z"``: (3 * order,) = ``[z0_t, z1_t, z2_t, z0_{t-1}, z1_{t-1}, z2_{t-1}, ...]``

``u_t`` is the command sent at step t; ``gyro_{t+1}`` is the reading it produced one control step later.

With ``sensors`` beyond ``[gyro]`` (see :mod:`hoapexp.regen.model.sensors`) "gyro" above reads "sensory
state": each sample of ``state_hist`` is the ns = ``state_dim`` values of the channels (gyro first), the
history is ns * order long and F predicts the whole next state, so that it can be rolled out over several
steps; the objective uses its gyro part. ``one_step_error`` and ``train_rms_`` report the gyro part.

The network: inputs are standardised, ``phi_k = exp(-||x_s - c_k||^2 / (2 sigma_k^2))`` with centres
``c_k`` from k-means and ``sigma_k = width_scale *`` (distance from ``c_k`` to its nearest other centre),
then ``gyro_{t+1} = W_rbf phi + W_lin x_s + b`` with the weights from ridge least squares.

``form="rbf_arx"`` (beyond the papers) is the RBF-ARX form of a time-delay RBF model (Peng, Ozaki et al.:
an ARX model whose coefficients are RBF networks of a scheduling variable). The units sit on the newest
command only, ``s = (cos theta_t, sin theta_t)`` (or the standardised ``z_t``), and each unit's output is an
affine function of the standardised regressors ``r`` = the state history and the command steps
``u_t - u_{t-1}, ...``::

    state_{t+1} = sum_k phi_k(s) (a_k + B_k r) + W_lin r + b

The plain form sees the phase rate only as the small difference of two neighbouring (cos, sin) points, next
to inputs that span the whole circle, so its units resolve the phase well and the rate poorly; here the rate
enters linearly with phase-dependent gains, which is how a position-servoed robot's body rate follows its
joint rates. Centres (k-means on s), widths and weights are fitted as above. ``n_centres`` counts the units.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import casadi
import numpy as np
from scipy.spatial.distance import cdist
from sklearn.cluster import KMeans
from sklearn.linear_model import Ridge

from hoapexp.components import named_under
from hoapexp.errors import ConfigError, DataError
from hoapexp.params import Check, Component, Constraint, Flag, Number, OneOf
from hoapexp.regen.model.products import cols, mm, mm2
from hoapexp.regen.model.sensors import SENSORS_ALLOWED, check_sensors, state_dim
from hoapexp.seeds import child_seed

_INPUTS = ("theta", "z")
_FORMS = ("rbf", "rbf_arx")


def u_width(input: str) -> int:
    """Number of values one command sample takes in ``u_hist`` (1 for theta, 3 for z)."""
    return 1 if input == "theta" else 3


def _check_runs(runs: Sequence, order: int, input: str, ns: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    if not isinstance(runs, list | tuple) or len(runs) == 0:
        raise DataError(
            "sensorimotor runs", "expected a non-empty list of (gyro, u) pairs", "pass [(gyro, u)]"
        )
    out = []
    for i, run in enumerate(runs):
        if len(run) != 2:
            raise DataError(f"sensorimotor run {i}", "is not a (state, u) pair", "pass [(state (T, ns), u)]")
        g = np.asarray(run[0], dtype=float)
        u = np.asarray(run[1], dtype=float)
        if g.ndim != 2 or g.shape[1] != ns:
            raise DataError(
                f"sensorimotor run {i}",
                f"the sensory state has shape {g.shape}, expected (T, {ns})",
                "build it with the model's sensors (hoapexp.regen.model.sensors.recording_state)",
            )
        want = (g.shape[0],) if input == "theta" else (g.shape[0], 3)
        if input == "theta" and u.ndim == 2 and u.shape[1] == 1:
            u = u[:, 0]
        if u.shape != want:
            raise DataError(
                f"sensorimotor run {i}", f"u has shape {u.shape}, expected {want} for input={input!r}"
            )
        if g.shape[0] < order + 1:
            raise DataError(
                f"sensorimotor run {i}", f"has {g.shape[0]} samples, needs at least order+1={order + 1}"
            )
        if not (np.isfinite(g).all() and np.isfinite(u).all()):
            raise DataError(f"sensorimotor run {i}", "contains NaN or inf", "drop or interpolate bad samples")
        out.append((g, u))
    return out


def make_histories(
    runs: Sequence, order: int, input: str = "theta", ns: int = 3
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack (history -> next gyro) samples from separate runs; delays never cross a run boundary.

    Each run is ``(state (T, ns), u)`` (the gyro, ns = 3, unless the model senses more) with ``u`` (T,)
    theta or (T, 3) z; sample t of a run uses ``state[t], ..., state[t-order+1]``,
    ``u[t], ..., u[t-order+1]`` and targets ``state[t+1]``.

    Returns ``G`` (N, ns*order), ``U`` (N, order*w) with w = 1 (theta) or 3 (z), ``Y`` (N, ns), histories
    ordered newest first as in the module docstring (ns = 3 for the gyro alone).
    """
    runs = _check_runs(runs, order, input, ns)
    gs, us, ys = [], [], []
    for g, u in runs:
        u2 = u.reshape(len(u), -1)
        t = np.arange(order - 1, len(g) - 1)  # the current step of each sample
        gs.append(np.concatenate([g[t - k] for k in range(order)], axis=1))
        us.append(np.concatenate([u2[t - k] for k in range(order)], axis=1))
        ys.append(g[t + 1])
    return np.concatenate(gs), np.concatenate(us), np.concatenate(ys)


JVP_IN = ["state_hist", "u_hist", "d_state_hist", "d_u_hist"]  # the inputs of to_casadi_jvp's functions


def _standardiser(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column means and standard deviations of X; a constant column (e.g. a joint never moved) gets scale 1
    so that it never divides by zero."""
    sd = X.std(axis=0)
    return X.mean(axis=0), np.where(sd > 1e-12, sd, 1.0)


def _sensors_ok(v) -> bool:
    try:
        check_sensors(v)
    except ConfigError:
        return False
    return True


class TimeDelayRBF(Component):
    """Time-delay RBF network ``gyro_{t+1} = F(gyro history, command history)``; see the module docstring.

    Parameters: ``order`` (delays of gyro and command, 2 in the paper), ``n_centres`` (k-means centres),
    ``width_scale`` (multiplies each centre's nearest-centre distance), ``ridge`` (ridge penalty on the
    output weights), ``input`` ("theta" or "z"), ``seed`` (k-means seed; None: 0), ``phase_steps`` (theta
    only, order >= 2: also give the network the phase steps theta_t - theta_{t-1}, ... as inputs of their own,
    not only as the small difference of two neighbouring (cos, sin) points; beyond the papers),
    ``sensors`` (the channels of the sensory state, see :mod:`hoapexp.regen.model.sensors`; ``["gyro"]`` is
    the papers' F), ``ensemble`` (1: one network; N > 1: N networks fitted on bootstrap resamples of the
    samples, each with its own k-means seed; F is their mean, and a horizon objective averages the
    members' rollout costs, see :meth:`member_models`), ``form`` ("rbf": the papers' network over the
    whole input; "rbf_arx": units on the newest command, each an affine function of the state history and
    the command steps, see the module docstring).
    """

    params: ClassVar[dict[str, Constraint]] = {
        "order": Number(1, integer=True),
        "n_centres": Number(1, integer=True),
        "width_scale": Number(0, low_open=True),
        "ridge": Number(0),
        "input": OneOf(*_INPUTS),
        "seed": Number(0, integer=True, none="0"),
        "phase_steps": Flag(),
        "sensors": Check(_sensors_ok, SENSORS_ALLOWED, ("bad!", ["tilt"], ["gyro", "gyro"])),
        "ensemble": Number(1, integer=True, note="1: one network"),
        "form": OneOf(*_FORMS),
    }

    def __init__(
        self,
        order: int = 2,
        n_centres: int = 60,
        width_scale: float = 1.0,
        ridge: float = 1e-6,
        input: str = "theta",
        seed: int | None = 0,
        phase_steps: bool = False,
        sensors: Sequence[str] = ("gyro",),
        ensemble: int = 1,
        form: str = "rbf",
    ):
        self.form = form
        self.ensemble = ensemble
        self.phase_steps = phase_steps
        self.sensors = sensors
        self.order = order
        self.n_centres = n_centres
        self.width_scale = width_scale
        self.ridge = ridge
        self.input = input
        self.seed = seed

    def check_params(self) -> None:
        """Raise :class:`ConfigError` for the first bad hyper-parameter (its key under ``sensorimotor``; the
        runner calls this before any work, ``fit`` again); the sensors become a tuple, gyro first."""
        with named_under("sensorimotor"):
            super().check_params()
        self.sensors = check_sensors(self.sensors)

    @property
    def _seed(self) -> int:
        """The k-means and bootstrap seed: ``seed``, 0 where it is None."""
        return 0 if self.seed is None else int(self.seed)

    @property
    def state_dim(self) -> int:
        """ns, the values of one sensory-state sample (3: the gyro alone)."""
        return state_dim(check_sensors(self.sensors))

    @property
    def u_dim(self) -> int:
        """Length of ``u_hist``: ``order`` for theta, ``3 * order`` for z."""
        return self.order * u_width(self.input)

    def _features(self, G: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Raw network input (N, D): gyro history then the command history (theta as cos, sin pairs)."""
        if self.input == "theta":
            cs = np.stack([np.cos(U), np.sin(U)], axis=2).reshape(len(U), -1)  # [c_t, s_t, c_t-1, s_t-1..]
            if self._steps():
                cs = np.concatenate([cs, U[:, :-1] - U[:, 1:]], axis=1)  # [theta_t - theta_t-1, ...]
            return np.concatenate([G, cs], axis=1)
        return np.concatenate([G, U], axis=1)

    def _steps(self) -> bool:
        return bool(self.phase_steps) and self.input == "theta" and self.order >= 2

    def _design(self, Xs: np.ndarray) -> np.ndarray:
        diff = Xs[:, None, :] - self.centres_[None, :, :]
        d2 = np.sum(diff**2, axis=2)
        phi = np.exp(-0.5 * d2 / self.widths_[None, :] ** 2)
        return np.concatenate([phi, Xs], axis=1)

    def _as_batch(self, G: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        G = np.atleast_2d(np.asarray(G, dtype=float))
        U = np.asarray(U, dtype=float)
        if U.ndim <= 1:
            U = U.reshape(len(G), -1)
        ns = self.state_dim
        if G.shape[1] != ns * self.order:
            raise DataError(
                "state_hist", f"has {G.shape[1]} values per sample, expected {ns}*order={ns * self.order}"
            )
        if U.shape != (len(G), self.u_dim):
            raise DataError(
                "u_hist", f"has shape {U.shape}, expected ({len(G)}, {self.u_dim}) for {self.input!r}"
            )
        return G, U

    # ------------------------------------------------------------------ API
    def fit(self, runs: Sequence) -> TimeDelayRBF:
        """Fit on several separate runs, each ``(state (T, ns), u (T,) theta | (T, 3) z)``; returns self."""
        self.check_params()
        G, U, Y = make_histories(runs, self.order, self.input, self.state_dim)
        if self.ensemble > 1:
            # members on bootstrap resamples of the samples, each with its own k-means seed
            rng = np.random.default_rng(self._seed)
            self.members_ = []
            for i in range(self.ensemble):
                idx = rng.integers(0, len(G), size=len(G))
                m = TimeDelayRBF(order=self.order, n_centres=self.n_centres, width_scale=self.width_scale,
                                 ridge=self.ridge, input=self.input, seed=child_seed(self._seed, i),
                                 phase_steps=self.phase_steps, sensors=self.sensors, form=self.form)
                self.members_.append(m._fit_arrays(G[idx], U[idx], Y[idx]))
            self.n_features_in_ = self.members_[0].n_features_in_
            self.train_rms_ = np.sqrt(np.mean((self.predict_batch(G, U) - Y) ** 2, axis=0))[:3]
            return self
        return self._fit_arrays(G, U, Y)

    def _fit_arrays(self, G: np.ndarray, U: np.ndarray, Y: np.ndarray) -> TimeDelayRBF:
        if self.form == "rbf_arx":
            return self._fit_arx(G, U, Y)
        X = self._features(G, U)
        self._check_samples(len(X))
        self.mean_, self.scale_ = _standardiser(X)
        Xs = (X - self.mean_) / self.scale_
        self._place_units(Xs)
        reg = Ridge(alpha=self.ridge, fit_intercept=True).fit(self._design(Xs), Y)
        self.coef_ = np.asarray(reg.coef_)  # (3, K + D)
        self.intercept_ = np.asarray(reg.intercept_)  # (3,)
        self.n_features_in_ = X.shape[1]
        self.train_rms_ = np.sqrt(np.mean((self.predict_batch(G, U) - Y) ** 2, axis=0))[:3]
        return self

    def _check_samples(self, n: int) -> None:
        if n < self.n_centres:
            raise DataError(
                "sensorimotor runs",
                f"give {n} samples, fewer than n_centres={self.n_centres}",
                "record more or lower sensorimotor.n_centres",
            )

    def _place_units(self, Xs: np.ndarray) -> None:
        """Centres by k-means on the standardised inputs, then their widths."""
        km = KMeans(n_clusters=self.n_centres, n_init=4, random_state=self._seed).fit(Xs)
        self.centres_ = km.cluster_centers_
        self.widths_ = self._widths(self.centres_)

    def _widths(self, C: np.ndarray) -> np.ndarray:
        """``width_scale`` x each centre's distance to its nearest other centre."""
        if len(C) > 1:
            d = cdist(C, C)
            np.fill_diagonal(d, np.inf)
            nn = d.min(axis=1)
            # duplicate centres (few distinct samples) would give zero width: floor at a tenth of the median
            nn = np.maximum(nn, max(0.1 * float(np.median(nn)), 1e-6))
        else:
            nn = np.ones(1)
        return self.width_scale * nn

    # ------------------------------------------------------------------ the RBF-ARX form
    def _arx_parts(self, G: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The scheduling input S (N, 2 | 3) and the raw regressors R (N, ns*order + steps)."""
        w = u_width(self.input)
        steps = U[:, : -w] - U[:, w:]  # u_t - u_{t-1}, u_{t-1} - u_{t-2}, ... (empty for order 1)
        S = np.stack([np.cos(U[:, 0]), np.sin(U[:, 0])], axis=1) if self.input == "theta" else U[:, :3]
        return S, np.concatenate([G, steps], axis=1)

    def _arx_design(self, S: np.ndarray, R: np.ndarray) -> np.ndarray:
        Ss = (S - self.s_mean_) / self.s_scale_
        phi = np.exp(-0.5 * cdist(Ss, self.centres_, "sqeuclidean") / self.widths_[None, :] ** 2)
        Rs = (R - self.mean_) / self.scale_
        R1 = np.concatenate([np.ones((len(R), 1)), Rs], axis=1)
        local = (phi[:, :, None] * R1[:, None, :]).reshape(len(R), -1)  # unit k's block: phi_k [1, r]
        return np.concatenate([local, Rs], axis=1)

    def _fit_arx(self, G: np.ndarray, U: np.ndarray, Y: np.ndarray) -> TimeDelayRBF:
        self._check_samples(len(G))
        S, R = self._arx_parts(G, U)
        if self.input == "theta":  # already on the unit circle
            self.s_mean_, self.s_scale_ = np.zeros(2), np.ones(2)
        else:
            self.s_mean_, self.s_scale_ = _standardiser(S)
        self.mean_, self.scale_ = _standardiser(R)
        self._place_units((S - self.s_mean_) / self.s_scale_)
        reg = Ridge(alpha=self.ridge, fit_intercept=True).fit(self._arx_design(S, R), Y)
        self.coef_ = np.asarray(reg.coef_)  # (ns, K (1 + R) + R)
        self.intercept_ = np.asarray(reg.intercept_)
        self.n_features_in_ = S.shape[1] + R.shape[1]
        self.train_rms_ = np.sqrt(np.mean((self.predict_batch(G, U) - Y) ** 2, axis=0))[:3]
        return self

    def _arx_inputs(self, state_hist, u_hist, d_state=None, d_u=None):
        """The RBF-ARX form's scheduling input S and raw regressors R as CasADi columns (the twins of
        :meth:`_arx_parts`): (S, R), with the tangents along (d_state, d_u) also (S, R, dS, dR)."""
        w = u_width(self.input)
        steps = range(self.u_dim - w)
        if self.input == "theta":
            c, s = casadi.cos(u_hist[0, :]), casadi.sin(u_hist[0, :])
            S = casadi.vertcat(c, s)
        else:
            S = u_hist[0:3, :]
        R = casadi.vertcat(state_hist, *[u_hist[i, :] - u_hist[i + w, :] for i in steps])
        if d_u is None:
            return S, R
        dS = casadi.vertcat(-s * d_u[0, :], c * d_u[0, :]) if self.input == "theta" else d_u[0:3, :]
        dR = casadi.vertcat(d_state, *[d_u[i, :] - d_u[i + w, :] for i in steps])
        return S, R, dS, dR

    def _arx_casadi(self, state_hist, u_hist):
        """The RBF-ARX form on N histories as columns, from matrix products (SX or MX): (ns, N)."""
        n = state_hist.shape[1]
        S, R = self._arx_inputs(state_hist, u_hist)
        Ss = (S - cols(self.s_mean_, n)) / cols(self.s_scale_, n)
        Rs = (R - cols(self.mean_, n)) / cols(self.scale_, n)
        k, ns, nr = self.centres_.shape[0], self.coef_.shape[0], Rs.shape[0]
        phi = self._units_casadi(Ss)  # (K, N)
        W = self.coef_
        M = W[:, : k * (nr + 1)].reshape(ns * k, nr + 1)  # row i*K + k: output i's gains of unit k
        P = mm(M, casadi.vertcat(casadi.DM.ones(1, n), Rs))  # (ns K, N)
        # sum each output's K units: column-major, (ns K, N) -> (K, ns N) puts them in one column
        local = casadi.reshape(casadi.sum1(casadi.reshape(casadi.repmat(phi, ns, 1) * P, k, ns * n)), ns, n)
        return local + mm(W[:, k * (nr + 1):], Rs) + cols(self.intercept_, n)

    def _arx_casadi_jvp(self, state_hist, u_hist, d_state, d_u):
        """:meth:`_arx_casadi` and its forward directional derivative along (d_state, d_u), each constant
        product done once on [value, tangent] columns -> ((ns, N), (ns, N))."""
        n = state_hist.shape[1]
        S, R, dS, dR = self._arx_inputs(state_hist, u_hist, d_state, d_u)
        Ss = (S - cols(self.s_mean_, n)) / cols(self.s_scale_, n)
        dSs = dS / cols(self.s_scale_, n)
        Rs = (R - cols(self.mean_, n)) / cols(self.scale_, n)
        dRs = dR / cols(self.scale_, n)
        k, ns, nr = self.centres_.shape[0], self.coef_.shape[0], Rs.shape[0]
        phi, dphi = self._units_casadi_jvp(Ss, dSs)
        W = self.coef_
        M = W[:, : k * (nr + 1)].reshape(ns * k, nr + 1)
        P, dP = mm2(M, casadi.vertcat(casadi.DM.ones(1, n), Rs), casadi.vertcat(casadi.DM.zeros(1, n), dRs))
        rep, drep = casadi.repmat(phi, ns, 1), casadi.repmat(dphi, ns, 1)

        def units_sum(X):  # each output's K units summed, as in _arx_casadi
            return casadi.reshape(casadi.sum1(casadi.reshape(X, k, ns * n)), ns, n)

        lin, dlin = mm2(W[:, k * (nr + 1):], Rs, dRs)
        y = units_sum(rep * P) + lin + cols(self.intercept_, n)
        return y, units_sum(drep * P + rep * dP) + dlin

    def _inputs(self, state_hist, u_hist, d_state=None, d_u=None):
        """The plain form's raw input as CasADi columns (the twin of :meth:`_features`: the state history,
        then (cos, sin) per phase sample, interleaved, and the phase steps); with the tangents along
        (d_state, d_u) also: (x, dx)."""
        if self.input != "theta":
            x = casadi.vertcat(state_hist, u_hist)
            return x if d_u is None else (x, casadi.vertcat(d_state, d_u))
        rows, drows = [], []
        for k in range(self.order):
            c, s = casadi.cos(u_hist[k, :]), casadi.sin(u_hist[k, :])
            rows += [c, s]
            if d_u is not None:
                drows += [-s * d_u[k, :], c * d_u[k, :]]
        if self._steps():
            rows += [u_hist[k, :] - u_hist[k + 1, :] for k in range(self.order - 1)]
            if d_u is not None:
                drows += [d_u[k, :] - d_u[k + 1, :] for k in range(self.order - 1)]
        x = casadi.vertcat(state_hist, *rows)
        return x if d_u is None else (x, casadi.vertcat(d_state, *drows))

    def _units_casadi_jvp(self, xs, dxs):
        """:meth:`_units_casadi` and its tangent along dxs: (phi, dphi), each (K, N)."""
        n, C = xs.shape[1], self.centres_
        Cx, Cdx = mm2(C, xs, dxs)
        d2 = casadi.repmat(casadi.sum1(xs**2), C.shape[0], 1) - 2 * Cx + cols(np.sum(C**2, axis=1), n)
        dd2 = casadi.repmat(2 * casadi.sum1(xs * dxs), C.shape[0], 1) - 2 * Cdx
        w2 = cols(self.widths_**2, n)
        phi = casadi.exp(-0.5 * d2 / w2)
        return phi, phi * (-0.5 * dd2 / w2)

    def casadi_dense_jvp(self, state_hist: casadi.MX, u_hist: casadi.MX, d_state: casadi.MX, d_u: casadi.MX):
        """:meth:`casadi_dense_expr` and its forward directional derivative along (d_state, d_u), written
        out so that each constant product runs once on [value, tangent] columns -> (F, dF), each (ns, N).
        CasADi's own forward mode of the dense form evaluates F again inside the derivative and does the
        tangent's products with its reference kernel: this costs about half as much (the phase NLP's
        gradient, see PhaseOptimiser)."""
        if getattr(self, "members_", None):
            parts = [m.casadi_dense_jvp(state_hist, u_hist, d_state, d_u) for m in self.members_]
            return (sum(a for a, _ in parts) / len(parts), sum(b for _, b in parts) / len(parts))
        if self.form == "rbf_arx":
            return self._arx_casadi_jvp(state_hist, u_hist, d_state, d_u)
        n = state_hist.shape[1]
        x, dx = self._inputs(state_hist, u_hist, d_state, d_u)
        xs = (x - cols(self.mean_, n)) / cols(self.scale_, n)
        dxs = dx / cols(self.scale_, n)
        k = self.centres_.shape[0]
        phi, dphi = self._units_casadi_jvp(xs, dxs)
        W = self.coef_
        a, da = mm2(W[:, :k], phi, dphi)
        b, db = mm2(W[:, k:], xs, dxs)
        return a + b + cols(self.intercept_, n), da + db

    def _units_casadi(self, xs):
        """The Gaussian units on N standardised inputs as columns, (K, N), from one (K, D) product:
        ``||x - c_k||^2 = ||x||^2 - 2 c_k . x + ||c_k||^2`` (instead of K * D scalar nodes)."""
        n, C = xs.shape[1], self.centres_
        d2 = (casadi.repmat(casadi.sum1(xs**2), C.shape[0], 1) - 2 * mm(C, xs)
              + cols(np.sum(C**2, axis=1), n))
        return casadi.exp(-0.5 * d2 / cols(self.widths_**2, n))

    def predict_batch(self, state_hist: np.ndarray, u_hist: np.ndarray) -> np.ndarray:
        """(N, ns*order) state histories and (N, u_dim) command histories (newest first) -> (N, ns)."""
        G, U = self._as_batch(state_hist, u_hist)
        if getattr(self, "members_", None):
            return np.mean([m.predict_batch(G, U) for m in self.members_], axis=0)
        if self.form == "rbf_arx":
            return self._arx_design(*self._arx_parts(G, U)) @ self.coef_.T + self.intercept_
        Xs = (self._features(G, U) - self.mean_) / self.scale_
        return self._design(Xs) @ self.coef_.T + self.intercept_

    def predict(self, state_hist: np.ndarray, u_hist: np.ndarray) -> np.ndarray:
        """One step: state_hist (ns*order,), u_hist (u_dim,), both newest first -> the next state (ns,)."""
        g = np.asarray(state_hist, dtype=float).reshape(1, -1)
        u = np.asarray(u_hist, dtype=float).reshape(1, -1)
        return self.predict_batch(g, u)[0]

    def one_step_error(self, runs: Sequence) -> np.ndarray:
        """RMS one-step prediction error per gyro axis (3,) on (held-out) runs, same format as fit."""
        G, U, Y = make_histories(runs, self.order, self.input, self.state_dim)
        return np.sqrt(np.mean((self.predict_batch(G, U) - Y) ** 2, axis=0))[:3]

    def rollout(self, state: np.ndarray, u: np.ndarray, starts: np.ndarray, horizon: int) -> np.ndarray:
        """F run open loop on a recording: from each step t of ``starts`` (t >= order - 1) on the recorded
        history, ``horizon`` steps ahead on the recorded commands ``u[t], u[t+1], ...``, each prediction fed
        back as the newest state. ``state`` (T, ns), ``u`` (T,) theta or (T, 3) z -> predictions
        (horizon, len(starts), ns); row h-1 predicts ``state[starts + h]``."""
        x, st, o = np.asarray(state, float), np.asarray(starts, int), self.order
        u2 = np.asarray(u, float).reshape(len(x), -1)
        G = np.concatenate([x[st - i] for i in range(o)], axis=1)
        out = []
        for h in range(1, horizon + 1):
            w = self.predict_batch(G, np.concatenate([u2[st + h - 1 - i] for i in range(o)], axis=1))
            out.append(w)
            G = np.concatenate([w, G[:, : -x.shape[1]]], axis=1)
        return np.stack(out)

    def member_models(self) -> list[TimeDelayRBF]:
        """The ensemble's networks (``ensemble`` > 1), else [self]: a rollout objective rolls each out on
        its own and averages the costs, so that the optimiser cannot exploit one network's error."""
        return list(getattr(self, "members_", None) or [self])

    def casadi_expr(self, state_hist: casadi.SX | casadi.MX, u_hist: casadi.SX | casadi.MX):
        """F as a CasADi expression of column vectors state_hist (ns*order), u_hist (u_dim), newest first."""
        if getattr(self, "members_", None):
            return sum(m.casadi_expr(state_hist, u_hist) for m in self.members_) / len(self.members_)
        if self.form == "rbf_arx":
            return self._arx_casadi(state_hist, u_hist)
        x = self._inputs(state_hist, u_hist)
        xs = (x - casadi.DM(self.mean_)) / casadi.DM(self.scale_)
        k = self.centres_.shape[0]
        diff = casadi.repmat(xs.T, k, 1) - casadi.DM(self.centres_)  # (K, D), same sums as numpy
        d2 = casadi.sum2(diff**2)
        phi = casadi.exp(-0.5 * d2 / casadi.DM(self.widths_**2))
        feat = casadi.vertcat(phi, xs)
        return casadi.mtimes(casadi.DM(self.coef_), feat) + casadi.DM(self.intercept_)

    def casadi_dense_expr(self, state_hist: casadi.MX, u_hist: casadi.MX) -> casadi.MX:
        """F as a few dense MX matrix operations (the same function as :meth:`casadi_expr`):
        ``||x - c_k||^2 = ||x||^2 - 2 c_k . x + ||c_k||^2``, so that each call is one (K, D) product instead
        of K * D scalar nodes. Evaluating a long rollout of F (a horizon objective) is then an order of
        magnitude cheaper than through the scalar (SX) expression. The arguments may have N columns (N
        histories at once, one matrix product for all of them): the result is then (ns, N)."""
        if getattr(self, "members_", None):
            return sum(m.casadi_dense_expr(state_hist, u_hist) for m in self.members_) / len(self.members_)
        if self.form == "rbf_arx":
            return self._arx_casadi(state_hist, u_hist)
        n = state_hist.shape[1]
        x = self._inputs(state_hist, u_hist)
        xs = (x - cols(self.mean_, n)) / cols(self.scale_, n)
        k = self.centres_.shape[0]
        phi = self._units_casadi(xs)
        W = self.coef_
        return mm(W[:, :k], phi) + mm(W[:, k:], xs) + cols(self.intercept_, n)

    def _check_fitted(self) -> None:
        if not (hasattr(self, "coef_") or getattr(self, "members_", None)):
            raise DataError("TimeDelayRBF", "is not fitted", "call fit(runs) first")

    def to_casadi(self, name: str = "F", dense: bool = False, batch: int = 1) -> casadi.Function:
        """``casadi.Function(name, [state_hist (ns*order), u_hist (u_dim)], [state_next (ns)])`` = predict
        (ns = 3 for the gyro alone; with more sensors the inputs and output are whole sensory states).
        ``dense=True``: built from MX matrix operations (:meth:`casadi_dense_expr`), for long rollouts;
        with ``batch`` N it takes N histories as columns and returns (ns, N).

        For ``input="theta"`` u_hist holds the raw phases ``[theta_t, theta_{t-1}, ...]`` (cos/sin inside).
        """
        self._check_fitted()
        if batch != 1 and not dense:
            raise DataError("to_casadi", f"batch={batch} needs dense=True")
        sym = casadi.MX if dense else casadi.SX
        g = sym.sym("state_hist", self.state_dim * self.order, batch)
        u = sym.sym("u_hist", self.u_dim, batch)
        expr = self.casadi_dense_expr(g, u) if dense else self.casadi_expr(g, u)
        return casadi.Function(name, [g, u], [expr], ["state_hist", "u_hist"], ["state_next"])

    def to_casadi_jvp(self, name: str = "F_jvp", batch: int = 1) -> casadi.Function:
        """``casadi.Function(name, [state_hist, u_hist, d_state_hist, d_u_hist], [state_next,
        d_state_next])``: F's dense form (as ``to_casadi(dense=True, batch=batch)``) and its forward
        directional derivative along the tangents (:meth:`casadi_dense_jvp`)."""
        self._check_fitted()
        g = casadi.MX.sym("state_hist", self.state_dim * self.order, batch)
        u = casadi.MX.sym("u_hist", self.u_dim, batch)
        dg = casadi.MX.sym("d_state_hist", self.state_dim * self.order, batch)
        du = casadi.MX.sym("d_u_hist", self.u_dim, batch)
        y, dy = self.casadi_dense_jvp(g, u, dg, du)
        return casadi.Function(name, [g, u, dg, du], [y, dy],
                               JVP_IN, ["state_next", "d_state_next"])
