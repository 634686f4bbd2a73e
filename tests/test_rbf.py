"""Time-delay RBF sensorimotor model: exact CasADi twin, fit on known systems, history layout, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from hoapexp.errors import ConfigError, DataError
from hoapexp.regen.model.rbf import TimeDelayRBF, make_histories
from hoapexp.regen.model.synthetic import latent_curve, latent_runs, phase_runs


@pytest.fixture(scope="module")
def phase_data():
    return phase_runs(n_runs=5, T=400, eps_theta=0.3, seed=0)


@pytest.fixture(scope="module")
def phase_model(phase_data):
    return TimeDelayRBF(order=2, n_centres=60, seed=0).fit(phase_data[:4])


@pytest.mark.parametrize(
    "order,input,steps,form",
    [(1, "theta", False, "rbf"), (2, "theta", False, "rbf"), (3, "theta", False, "rbf"),
     (2, "z", False, "rbf"), (3, "theta", True, "rbf"), (1, "theta", False, "rbf_arx"),
     (3, "theta", False, "rbf_arx"), (2, "z", False, "rbf_arx")],
)
def test_to_casadi_equals_predict(order, input, steps, form):
    rng = np.random.default_rng(order)
    if input == "theta":
        runs = phase_runs(n_runs=2, T=150, seed=order)
    else:
        runs, _ = latent_runs(latent_curve(0), n_runs=2, T=150, seed=order)
    m = TimeDelayRBF(order=order, n_centres=20, input=input, seed=1, phase_steps=steps, form=form).fit(runs)
    if form == "rbf":
        n_u = 2 * order + (order - 1) * steps if input == "theta" else 3 * order
    else:  # the scheduling input (cos, sin | z_t) and the command steps
        n_u = 2 + (order - 1) if input == "theta" else 3 + 3 * (order - 1)
    assert m.n_features_in_ == 3 * order + n_u
    F = m.to_casadi()
    assert F.name_in() == ["state_hist", "u_hist"] and F.size1_in(0) == 3 * order
    assert F.size1_in(1) == m.u_dim == order * (1 if input == "theta" else 3)
    G = rng.normal(scale=1.0, size=(40, 3 * order))
    U = rng.uniform(-12, 12, size=(40, m.u_dim)) if input == "theta" else rng.normal(size=(40, m.u_dim))
    batch = m.predict_batch(G, U)
    Fd = m.to_casadi(dense=True)  # the MX matrix form, for long rollouts
    for g, u, yb in zip(G, U, batch, strict=True):
        y = m.predict(g, u)
        np.testing.assert_allclose(np.asarray(F(g, u)).ravel(), y, rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.asarray(Fd(g, u)).ravel(), y, rtol=0, atol=1e-10)
        np.testing.assert_allclose(yb, y, rtol=0, atol=1e-12)
    # the batched MX form: 40 histories as columns
    Fb = m.to_casadi(dense=True, batch=len(G))
    np.testing.assert_allclose(np.asarray(Fb(G.T, U.T)).T, batch, rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    "input,steps,form,ensemble",
    [("theta", True, "rbf", 1), ("z", False, "rbf", 1), ("theta", False, "rbf_arx", 1),
     ("z", False, "rbf_arx", 1), ("theta", False, "rbf_arx", 2)],
)
def test_jvp_is_the_forward_derivative_of_the_dense_form(input, steps, form, ensemble):
    """to_casadi_jvp: the dense form's value and its directional derivative (written out, each constant
    product on [value, tangent] columns) equal CasADi's own forward mode and central differences."""
    import casadi

    order, rng = 3, np.random.default_rng(5)
    if input == "theta":
        runs = phase_runs(n_runs=2, T=150, seed=2)
    else:
        runs, _ = latent_runs(latent_curve(0), n_runs=2, T=150, seed=2)
    m = TimeDelayRBF(order=order, n_centres=12, input=input, seed=1, phase_steps=steps, form=form,
                     ensemble=ensemble).fit(runs)
    n = 4
    F, J = m.to_casadi(dense=True, batch=n), m.to_casadi_jvp(batch=n)
    g, dg = casadi.MX.sym("g", 3 * order, n), casadi.MX.sym("dg", 3 * order, n)
    u, du = casadi.MX.sym("u", m.u_dim, n), casadi.MX.sym("du", m.u_dim, n)
    ad = casadi.Function("ad", [g, u, dg, du], [casadi.jtimes(casadi.vec(F(g, u)), casadi.vertcat(
        casadi.vec(g), casadi.vec(u)), casadi.vertcat(casadi.vec(dg), casadi.vec(du)))])
    args = [rng.normal(scale=0.5, size=(3 * order, n)), rng.uniform(-6, 6, size=(m.u_dim, n)),
            rng.normal(size=(3 * order, n)), rng.normal(size=(m.u_dim, n))]
    y, dy = (np.asarray(a) for a in J(*args))
    np.testing.assert_allclose(y, np.asarray(F(*args[:2])), rtol=0, atol=1e-10)
    np.testing.assert_allclose(dy.ravel(order="F"), np.asarray(ad(*args)).ravel(), rtol=1e-9, atol=1e-10)
    h = 1e-6
    central = (np.asarray(F(args[0] + h * args[2], args[1] + h * args[3]))
               - np.asarray(F(args[0] - h * args[2], args[1] - h * args[3]))) / (2 * h)
    np.testing.assert_allclose(dy, central, rtol=1e-5, atol=1e-6)


def test_fits_phase_system_held_out(phase_data, phase_model):
    held = phase_data[4:]
    err = phase_model.one_step_error(held)
    g = held[0][0]
    persistence = np.sqrt(np.mean((g[2:] - g[1:-1]) ** 2, axis=0))  # predict gyro_{t+1} = gyro_t
    assert err.shape == (3,)
    assert np.all(err < 0.06 * g.std(axis=0)), err
    assert np.all(err < 0.25 * persistence), (err, persistence)
    # the held-out error is close to the training error: no overfitting at 60 centres / 1600 samples
    assert np.all(err < 1.5 * phase_model.train_rms_)


def test_fits_latent_system_held_out():
    runs, _ = latent_runs(latent_curve(0), n_runs=5, T=400, seed=0)
    m = TimeDelayRBF(input="z", seed=0).fit(runs[:4])
    err = m.one_step_error(runs[4:])
    assert np.all(err < 0.1 * runs[4][0].std(axis=0)), err


def test_phase_steps_input_helps_where_the_rate_matters():
    """The synthetic phase system is driven by sin(theta_t - theta_{t-1}) among others: with the step as an
    input of its own the held-out error is lower than with the (cos, sin) pairs alone."""
    runs = phase_runs(n_runs=5, T=400, eps_theta=0.3, seed=2)
    plain = TimeDelayRBF(order=2, n_centres=40, seed=0).fit(runs[:4]).one_step_error(runs[4:])
    steps = TimeDelayRBF(order=2, n_centres=40, seed=0, phase_steps=True).fit(runs[:4])
    steps = steps.one_step_error(runs[4:])
    assert np.all(steps < plain), (steps, plain)


def test_rbf_arx_follows_a_rate_with_a_phase_dependent_gain():
    """On a body whose rate follows the phase rate with a phase-dependent gain (a position-servoed walker,
    ``synthetic.servo_phase_runs``), the RBF-ARX form rolls out 10 steps far better than the plain network,
    with or without the phase steps as inputs, and with fewer units."""
    from hoapexp.regen.model.synthetic import servo_phase_runs

    runs = servo_phase_runs(n_runs=5, T=400, seed=3)
    held = runs[4:]
    plain = TimeDelayRBF(order=2, n_centres=60, seed=0).fit(runs[:4])
    steps = TimeDelayRBF(order=2, n_centres=60, seed=0, phase_steps=True).fit(runs[:4])
    arx = TimeDelayRBF(order=2, n_centres=16, seed=0, form="rbf_arx").fit(runs[:4])
    e_plain, e_steps, e_arx = (_rollout_error(m, held, 10, 3) for m in (plain, steps, arx))
    assert e_arx < 0.25 * e_steps < 0.25 * e_plain, (e_arx, e_steps, e_plain)
    assert np.all(arx.one_step_error(held) < 0.02 * held[0][0].std(axis=0))
    # an ensemble's members have the form too
    ens = TimeDelayRBF(order=2, n_centres=16, seed=0, form="rbf_arx", ensemble=2).fit(runs[:4])
    assert [m.form for m in ens.member_models()] == ["rbf_arx"] * 2
    assert _rollout_error(ens, held, 10, 3) < 0.25 * e_steps


def test_theta_is_continuous_across_two_pi(phase_model):
    g = np.linspace(-0.5, 0.5, 6)
    th = np.array([0.3, 0.1])
    np.testing.assert_allclose(phase_model.predict(g, th), phase_model.predict(g, th + 2 * np.pi), atol=1e-10)


def test_histories_are_newest_first_and_never_cross_runs():
    g1 = np.arange(15.0).reshape(5, 3)
    g2 = 100 + np.arange(12.0).reshape(4, 3)
    G, U, Y = make_histories([(g1, np.arange(5.0)), (g2, 10 + np.arange(4.0))], order=2)
    assert G.shape == (3 + 2, 6) and U.shape == (5, 2) and Y.shape == (5, 3)
    np.testing.assert_array_equal(G[0], np.concatenate([g1[1], g1[0]]))
    np.testing.assert_array_equal(U[0], [1.0, 0.0])
    np.testing.assert_array_equal(Y[0], g1[2])
    np.testing.assert_array_equal(G[3], np.concatenate([g2[1], g2[0]]))  # first sample of run 2
    np.testing.assert_array_equal(Y[2], g1[4])


def test_bad_input_raises():
    g = np.zeros((50, 3))
    with pytest.raises(ConfigError):
        TimeDelayRBF(input="phase").fit([(g, np.zeros(50))])
    with pytest.raises(ConfigError, match="sensorimotor.form"):
        TimeDelayRBF(form="arx").fit([(g, np.zeros(50))])
    with pytest.raises(DataError):
        TimeDelayRBF(n_centres=100, form="rbf_arx").fit([(g, np.zeros(50))])
    with pytest.raises(DataError):
        TimeDelayRBF(n_centres=5).fit([(g, np.zeros((50, 2)))])
    with pytest.raises(DataError):
        TimeDelayRBF(n_centres=5).fit([(np.full((50, 3), np.nan), np.zeros(50))])
    with pytest.raises(DataError):
        TimeDelayRBF(n_centres=100).fit([(g, np.zeros(50))])
    with pytest.raises(DataError):
        TimeDelayRBF().to_casadi()


def test_predict_shape_errors(phase_model):
    with pytest.raises(DataError):
        phase_model.predict(np.zeros(3), np.zeros(2))
    with pytest.raises(DataError):
        phase_model.predict(np.zeros(6), np.zeros(3))


def _rollout_error(m, runs, H: int, ns: int) -> float:
    """RMS gyro error of m rolled out H steps on the recorded phases, its predictions fed back."""
    errs = []
    for x, th in runs:
        st = np.arange(m.order - 1, len(x) - H - 1, 3)
        errs.append(m.rollout(x[:, :ns], th, st, H)[-1][:, :3] - x[st + H, :3])
    return float(np.sqrt(np.mean(np.concatenate(errs) ** 2)))


def test_rollout_feeds_predictions_back(phase_data, phase_model):
    """rollout's first step is predict on the recorded history; its second feeds that prediction back."""
    g, th = phase_data[4]
    st = np.array([1, 7, 30])
    pred = phase_model.rollout(g, th, st, 2)
    assert pred.shape == (2, 3, 3)
    for j, t in enumerate(st):
        w1 = phase_model.predict(np.concatenate([g[t], g[t - 1]]), [th[t], th[t - 1]])
        np.testing.assert_allclose(pred[0, j], w1, rtol=0, atol=1e-12)
        w2 = phase_model.predict(np.concatenate([w1, g[t]]), [th[t + 1], th[t]])
        np.testing.assert_allclose(pred[1, j], w2, rtol=0, atol=1e-12)


def test_sensory_state_f_rolls_out_better_where_the_gyro_hides_the_state():
    """sensors=[gyro, tilt]: F predicts the whole state (its CasADi twin too); on a system whose tilt
    the gyro alone does not show, its 10-step rollout of the gyro beats the gyro-only F's."""
    from hoapexp.regen.model.synthetic import tilt_phase_runs

    runs = tilt_phase_runs(n_runs=5, T=400, seed=0)
    rich = TimeDelayRBF(order=2, n_centres=60, seed=0, sensors=["gyro", "tilt"]).fit(runs[:4])
    gyro = TimeDelayRBF(order=2, n_centres=60, seed=0).fit([(x[:, :3], t) for x, t in runs[:4]])
    assert rich.state_dim == 5 and rich.sensors == ("gyro", "tilt")
    assert rich.train_rms_.shape == (3,) and rich.one_step_error(runs[4:]).shape == (3,)
    F = rich.to_casadi()
    assert F.size1_in(0) == 10 and F.size1_out(0) == 5
    rng = np.random.default_rng(0)
    for _ in range(5):
        g, u = rng.normal(size=10), rng.uniform(-7, 7, size=2)
        np.testing.assert_allclose(np.asarray(F(g, u)).ravel(), rich.predict(g, u), rtol=0, atol=1e-10)
    e_rich = _rollout_error(rich, runs[4:], 10, 5)
    e_gyro = _rollout_error(gyro, [(x[:, :3], t) for x, t in runs[4:]], 10, 3)
    assert e_rich < 0.7 * e_gyro, (e_rich, e_gyro)
    with pytest.raises(DataError, match="expected \\(T, 5\\)"):
        TimeDelayRBF(order=2, n_centres=10, sensors=["gyro", "tilt"]).fit([(x[:, :3], t) for x, t in runs])
    with pytest.raises(DataError, match="5\\*order"):
        rich.predict(np.zeros(6), np.zeros(2))


@pytest.mark.parametrize("bad", [["tilt", "gyro"], ["gyro", "gyro"], ["gyro", "sonar"], "gyro", []])
def test_bad_sensors(bad):
    with pytest.raises(ConfigError, match="sensorimotor.sensors"):
        TimeDelayRBF(sensors=bad).check_params()


def test_tilt_from_quat_and_state_layout():
    from hoapexp.regen.model.sensors import sensor_state, tilt_from_quat

    def quat(axis, a):
        return np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * np.asarray(axis, float)])

    np.testing.assert_allclose(tilt_from_quat(quat([1, 0, 0], 0.3)), [0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(tilt_from_quat(quat([0, 1, 0], -0.2)), [0.0, -0.2], atol=1e-12)
    # yaw is not tilt, and the yaw channel is the heading
    np.testing.assert_allclose(tilt_from_quat(quat([0, 0, 1], 1.0)), [0.0, 0.0], atol=1e-12)
    yawed = sensor_state(np.zeros(3), quat([0, 0, 1], -0.4), np.zeros(3), ["gyro", "tilt", "yaw"])
    np.testing.assert_allclose(yawed, [0, 0, 0, 0, 0, -0.4], atol=1e-12)
    q = np.stack([quat([1, 0, 0], 0.1), quat([0, 1, 0], 0.2)])
    s = sensor_state(np.ones((2, 3)), q, 10 * np.ones((2, 3)), ["gyro", "acc", "tilt"])
    np.testing.assert_allclose(s, [[1, 1, 1, 1, 1, 1, 0.1, 0], [1, 1, 1, 1, 1, 1, 0, 0.2]], atol=1e-12)
