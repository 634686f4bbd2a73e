"""Synthetic sensorimotor systems with known dynamics, for tests and the optimiser benchmark.

Both are stable linear filters of the gyro driven by a nonlinear function of the command, so a
second-order time-delay model is exactly right for them:

- phase: ``g_{t+1} = A g_t + B h(theta_t, theta_{t-1}) + noise`` with h the first two harmonics of theta
  and the phase step's sine (a faster phase shakes more, like a faster gait);
- latent: ``g_{t+1} = A g_t + B tanh(C z_t + d) + E (z_t - z_{t-1}) + noise`` with z wandering inside a
  tube around a random closed curve (a random CNLPCA-style decoder).

- servo: the body rate follows the phase rate with a phase-dependent gain (``servo_phase_runs``).

Each generator returns what the model is fitted on (a list of runs) with the ground truth it came from.
"""

from __future__ import annotations

import numpy as np

from hoapexp.regen.model.nlpca import curve_numpy, mlp_numpy, random_mlp

_A = np.array([[0.80, 0.05, 0.00], [-0.05, 0.70, 0.05], [0.00, -0.05, 0.60]])


def phase_features(theta: np.ndarray, theta_prev: np.ndarray) -> np.ndarray:
    """(N,) phases -> (N, 5) drive of the phase system."""
    return np.stack(
        [np.cos(theta), np.sin(theta), np.cos(2 * theta), np.sin(2 * theta), np.sin(theta - theta_prev)],
        axis=1,
    )


_B = np.random.default_rng(1234).normal(scale=0.15, size=(3, 5))  # the phase systems are fixed; runs vary


def _b_drive(theta: np.ndarray, theta_prev: np.ndarray) -> np.ndarray:
    return phase_features(theta, theta_prev) @ _B.T


def _phase_system_runs(n_runs: int, T: int, eps_theta: float, noise: float, seed: int, dim: int, step,
                       drive_of=_b_drive) -> list[tuple[np.ndarray, np.ndarray]]:
    """Runs of ``x_{t+1} = step(x_t, drive_t, noise_t)`` (x of ``dim`` values from 0) driven by phases with
    random steps in (0, eps_theta] from a random start; drive (3,) = ``drive_of(theta_t, theta_{t-1})``,
    by default B h(theta_t, theta_{t-1})."""
    rng = np.random.default_rng(seed)
    runs = []
    for _ in range(n_runs):
        theta = rng.uniform(0, 2 * np.pi) + np.cumsum(rng.uniform(1e-3, eps_theta, size=T))
        drive = drive_of(theta, np.concatenate([[theta[0]], theta[:-1]]))
        x = np.zeros((T, dim))
        for t in range(T - 1):
            x[t + 1] = step(x[t], drive[t], noise * rng.normal(size=3))
        runs.append((x, theta))
    return runs


def phase_runs(
    n_runs: int = 4, T: int = 400, eps_theta: float = 0.3, noise: float = 0.005, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Runs ``[(gyro (T, 3), theta (T,)), ...]`` with random phase steps in (0, eps_theta]."""
    return _phase_system_runs(n_runs, T, eps_theta, noise, seed, 3, lambda g, d, e: _A @ g + d + e)


def latent_curve(seed: int = 0, hidden: int = 6) -> list:
    """A random closed curve in 3-D: CNLPCA-style decoder params, input [sin theta, cos theta]."""
    return random_mlp([2, hidden, 3], ["tanh", "linear"], scale=1.5, seed=seed)


def latent_runs(
    curve_params: list,
    n_runs: int = 4,
    T: int = 400,
    eps_theta: float = 0.3,
    tube_radius: float = 0.1,
    noise: float = 0.005,
    seed: int = 0,
):
    """Runs ``[(gyro (T, 3), z (T, 3)), ...]`` with z inside the tube, and the phases ``[(T,), ...]``."""
    rng = np.random.default_rng(seed)
    sys_rng = np.random.default_rng(4321)
    B = sys_rng.normal(scale=0.2, size=(3, 4))
    C = sys_rng.normal(scale=1.5, size=(4, 3))
    d = sys_rng.normal(scale=0.5, size=4)
    E = sys_rng.normal(scale=0.5, size=(3, 3))
    runs, thetas = [], []
    for _ in range(n_runs):
        theta = rng.uniform(0, 2 * np.pi) + np.cumsum(rng.uniform(1e-3, eps_theta, size=T))
        off = rng.normal(size=(T, 3))
        off *= (tube_radius * rng.uniform(0, 1, size=T) / np.linalg.norm(off, axis=1))[:, None]
        z = curve_numpy(curve_params, theta) + off
        drive = np.tanh(z @ C.T + d) @ B.T + np.diff(z, axis=0, prepend=z[:1]) @ E.T
        g = np.zeros((T, 3))
        for t in range(T - 1):
            g[t + 1] = _A @ g[t] + drive[t] + noise * rng.normal(size=3)
        runs.append((g, z))
        thetas.append(theta)
    return runs, thetas


def latent_problem(curve_params: list, n_joints: int = 20, margin: float = 0.02, seed: int = 1):
    """A random NLPCA-style decoder (3-25-J) with its z-scoring and joint limits around the curve.

    The limits are the decoded curve's range per joint widened by ``margin`` of that range, so leaving the
    curve by a tube's width can break them: the latent optimiser's limits are then active.
    Returns ``(decoder_params, x_mean (J,), x_std (J,), q_lower (J,), q_upper (J,))``.
    """
    rng = np.random.default_rng(seed)
    dec = random_mlp([3, 25, n_joints], ["tanh", "linear"], seed=seed)
    x_mean = rng.normal(size=n_joints)
    x_std = np.abs(rng.normal(size=n_joints)) + 0.5
    q = mlp_numpy(dec, curve_numpy(curve_params, np.linspace(0, 2 * np.pi, 400))) * x_std + x_mean
    lo, hi = q.min(0), q.max(0)
    pad = margin * (hi - lo)
    return dec, x_mean, x_std, lo - pad, hi + pad


def tilt_phase_runs(
    n_runs: int = 4, T: int = 400, eps_theta: float = 0.3, noise: float = 0.005, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Runs ``[(state (T, 5), theta (T,)), ...]`` of a system with a state the gyro alone does not show:
    the tilt (2) integrates the first two gyro axes and pulls them back nonlinearly, like a torso that
    leans and rocks on its feet, ``tilt_{t+1} = tilt_t + 0.1 g_t[:2]``,
    ``g_{t+1} = 0.9 g_t - 0.3 [tanh(4 tilt_t), 0] + (1 + 0.5 tanh(5 tilt_x)) B h(theta_t, theta_{t-1})``;
    the state is ``[g (3), tilt (2)]``, the layout of ``sensors=[gyro, tilt]``."""
    def step(x, drive, e):
        g, tilt = x[:3], x[3:]
        pull = np.concatenate([0.3 * np.tanh(4.0 * tilt), [0.0]])
        gain = 1 + 0.5 * np.tanh(5.0 * tilt[0])
        return np.concatenate([0.9 * g - pull + gain * drive + e, tilt + 0.1 * g[:2]])

    return _phase_system_runs(n_runs, T, eps_theta, noise, seed, 5, step)


_J = np.random.default_rng(99).normal(scale=0.5, size=(3, 5))


def servo_phase_runs(
    n_runs: int = 4, T: int = 400, eps_theta: float = 0.3, noise: float = 0.005, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Runs ``[(gyro (T, 3), theta (T,)), ...]`` of a position-servoed body: its rate lags the joints' and
    follows their rate with a phase-dependent gain, ``g_{t+1} = 0.7 g_t + 0.3 J(theta_t) (theta_t -
    theta_{t-1}) / (eps_theta / 2)`` with J(theta) (3,) from the first two harmonics of theta (a walker's
    body turns as fast as its legs swing, more at some phases than at others)."""
    def drive_of(theta, theta_prev):
        h = np.stack([np.ones_like(theta), np.cos(theta), np.sin(theta), np.cos(2 * theta),
                      np.sin(2 * theta)], axis=1)
        return 0.3 * (h @ _J.T) * ((theta - theta_prev) / (eps_theta / 2))[:, None]

    return _phase_system_runs(n_runs, T, eps_theta, noise, seed, 3, lambda g, d, e: 0.7 * g + d + e,
                              drive_of)
