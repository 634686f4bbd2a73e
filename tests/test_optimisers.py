"""Phase and latent optimisers: the answer is the interval's best, constraints hold, failures fall back."""

from __future__ import annotations

import math
import os
import shutil

import casadi
import numpy as np
import pytest

from hoapexp.errors import ConfigError, DataError
from hoapexp.regen.model.nlpca import curve_numpy, mlp_numpy
from hoapexp.regen.model.rbf import TimeDelayRBF
from hoapexp.regen.model.synthetic import latent_curve, latent_problem, latent_runs, phase_runs
from hoapexp.regen.objective.terms import Lag, Predicted, Rate, RateChange
from hoapexp.regen.optimise.latent import Latent3DOptimiser
from hoapexp.regen.optimise.phase import PhaseOptimiser


class NaNGradRBF(TimeDelayRBF):
    """F whose values are right but whose gradient is NaN: the grid works, every NLP fails."""

    def to_casadi(self, name: str = "F") -> casadi.Function:
        F = super().to_casadi(name)
        g = casadi.SX.sym("g", 3 * self.order)
        u = casadi.SX.sym("u", self.u_dim)
        # value 1e-300 * sqrt(0) = 0; derivative 1e-300 * (1 / (2 sqrt 0)) * 0 = NaN
        return casadi.Function(name, [g, u], [F(g, u) + 1e-300 * casadi.sqrt(casadi.fmax(u[0] - 1e9, 0))])


class NaNRBF(TimeDelayRBF):
    """F that is NaN everywhere: neither grid nor NLP has anything to go on."""

    def to_casadi(self, name: str = "F") -> casadi.Function:
        F = super().to_casadi(name)
        g = casadi.SX.sym("g", 3 * self.order)
        u = casadi.SX.sym("u", self.u_dim)
        return casadi.Function(name, [g, u], [F(g, u) * casadi.sqrt(-1 - u[0] ** 2)])


@pytest.fixture(scope="module")
def phase_setup():
    runs = phase_runs(n_runs=5, T=300, eps_theta=0.3, seed=0)
    return TimeDelayRBF(seed=0).fit(runs[:4]), runs[4]


@pytest.fixture(scope="module")
def latent_setup():
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=4, T=300, seed=0)
    model = TimeDelayRBF(input="z", seed=0).fit(runs[:3])
    return model, curve, latent_problem(curve), runs[3], thetas[3]


def _phase_steps(run, n, seed):
    """n random (state_hist, theta_hist) pairs from a held-out run, with random past phases."""
    rng = np.random.default_rng(seed)
    g, th = run
    for t in rng.integers(2, len(g), size=n):
        yield np.concatenate([g[t], g[t - 1]]), np.array([th[t - 1], th[t - 1] - rng.uniform(0, 0.3)])


@pytest.mark.parametrize("bad", [0.0, -0.1, 2 * math.pi, 7.0, float("nan"), "a"])
def test_bad_eps_theta_raises_config_error(bad):
    with pytest.raises(ConfigError, match="eps_theta"):
        PhaseOptimiser(eps_theta=bad)
    with pytest.raises(ConfigError, match="eps_theta"):
        Latent3DOptimiser(eps_theta=bad)


def test_other_bad_settings_raise():
    with pytest.raises(ConfigError, match="config 'solver'"):
        PhaseOptimiser(solver="newton")
    # a negative weight of the objective stops at the term's construction, before any optimiser takes it
    with pytest.raises(ConfigError, match="config 'weights'"):
        Predicted("gyro", (1.0, -1.0, 1.0))
    with pytest.raises(ConfigError, match="config 'tube_radius'"):
        Latent3DOptimiser(tube_radius=-0.1)


@pytest.mark.parametrize("eps", [0.1, 0.5, 1.5])
def test_phase_matches_dense_grid(phase_setup, eps):
    model, run = phase_setup
    opt = PhaseOptimiser(eps_theta=eps).setup(model)
    several = 0
    for gh, thh in _phase_steps(run, 40, seed=int(10 * eps)):
        theta, info = opt.step(gh, thh)
        assert thh[0] < theta <= thh[0] + eps + 1e-12
        assert not info["fallback_used"], info
        dense = opt.objective(gh, thh, thh[0] + eps * opt.dense_s_)
        # the dense grid's resolution at its best point: how much Gamma changes to its neighbours
        k = int(np.argmin(dense))
        tol = np.abs(dense[max(k - 1, 0) : k + 2] - dense[k]).max() + 1e-12
        assert info["objective"] <= dense.min() + tol, (info, dense.min(), tol)
        assert info["objective"] == pytest.approx(
            float(opt.objective(gh, thh, theta)[0]), rel=1e-9, abs=1e-14
        )
        _, f_dense = opt.dense_search(gh, thh)
        assert f_dense == pytest.approx(dense.min(), rel=1e-12)
        inner = np.sum((dense[1:-1] < dense[:-2]) & (dense[1:-1] < dense[2:]))
        ends = int(dense[0] < dense[1]) + int(dense[-1] < dense[-2])
        several += inner + ends >= 2
    assert len(opt.solve_times_) == 40 and all(t > 0 for t in opt.solve_times_)
    if eps >= 0.5:  # the wider intervals really test the non-convex case
        assert several >= 5, several


def test_phase_ipopt_and_grid_solvers(phase_setup):
    model, run = phase_setup
    grid = PhaseOptimiser(eps_theta=0.5, solver="grid").setup(model)
    ipopt = PhaseOptimiser(eps_theta=0.5, solver="ipopt").setup(model)
    for gh, thh in _phase_steps(run, 8, seed=3):
        th_g, info_g = grid.step(gh, thh)
        th_i, info_i = ipopt.step(gh, thh)
        assert info_g["status"] == "grid" and info_g["n_iter"] == 0
        assert info_i["success"] and info_i["objective"] <= info_g["objective"] + 1e-12


def test_phase_nlp_failure_falls_back_to_grid(phase_setup, caplog):
    _, run = phase_setup
    runs = phase_runs(n_runs=2, T=200, seed=1)
    bad = NaNGradRBF(n_centres=20, seed=0).fit(runs)
    grid = PhaseOptimiser(eps_theta=0.3, solver="grid").setup(bad)
    for solver in ("sqpmethod", "ipopt"):
        opt = PhaseOptimiser(eps_theta=0.3, solver=solver).setup(bad)
        for gh, thh in _phase_steps(run, 3, seed=4):
            theta, info = opt.step(gh, thh)
            assert info["fallback_used"] and not info["success"], info
            assert theta == grid.step(gh, thh)[0]
        assert opt.fallback_steps_ == [0, 1, 2]
    assert "using the grid's best" in caplog.text


def test_phase_all_nan_model_never_raises():
    bad = NaNRBF(n_centres=20, seed=0).fit(phase_runs(n_runs=2, T=200, seed=1))
    opt = PhaseOptimiser(eps_theta=0.3).setup(bad)
    theta, info = opt.step(np.zeros(6), [1.0, 0.9])
    assert info["fallback_used"] and theta == pytest.approx(1.3)


def test_phase_bad_histories_raise(phase_setup):
    opt = PhaseOptimiser().setup(phase_setup[0])
    with pytest.raises(DataError):
        opt.step(np.zeros(3), [0.0, 0.0])
    with pytest.raises(DataError):
        opt.step(np.zeros(6), [])
    with pytest.raises(ConfigError):
        PhaseOptimiser().setup(TimeDelayRBF(input="z"))


def _latent_steps(run, thetas, n, seed):
    rng = np.random.default_rng(seed)
    g, z = run
    for t in rng.integers(2, len(g), size=n):
        yield np.concatenate([g[t], g[t - 1]]), z[t - 1], thetas[t - 1]


@pytest.mark.parametrize("solver", ["sqpmethod", "ipopt"])
def test_latent_respects_tube_and_limits(latent_setup, solver):
    model, curve, (dec, xm, xs, lo, hi), run, thetas = latent_setup
    r, eps = 0.1, 0.3
    opt = Latent3DOptimiser(eps_theta=eps, tube_radius=r, solver=solver).setup(
        model, curve, dec, xm, xs, lo, hi
    )
    n, better, touching = 12 if solver == "ipopt" else 30, 0, 0
    for gh, zh, th_prev in _latent_steps(run, thetas, n, seed=5):
        z, theta, info = opt.step(gh, zh, th_prev)
        assert th_prev < theta <= th_prev + eps + 1e-12
        assert not info["fallback_used"], info
        # constraints checked independently of CasADi
        dist = np.linalg.norm(z - curve_numpy(curve, theta)[0])
        q = mlp_numpy(dec, z) * xs + xm
        assert dist <= r + 1e-6
        assert np.all(q >= lo - 1e-6) and np.all(q <= hi + 1e-6)
        # no worse than the on-curve grid it started from, and than the dense on-curve search
        assert info["objective"] <= info["grid_objective"] + 1e-12
        _, _, f_dense = opt.dense_search(gh, zh, th_prev)
        better += info["objective"] <= f_dense + 1e-9
        touching += dist > r - 1e-4 or np.any(np.minimum(q - lo, hi - q) < 1e-4)
        w = model.predict(gh, np.concatenate([z, zh]))
        assert info["objective"] == pytest.approx(float(np.sum(w**2)), rel=1e-7)
    assert better >= 0.9 * n, better
    assert touching >= 1  # the constraints were active somewhere: they were really tested


def test_latent_failure_falls_back(latent_setup):
    _, curve, (dec, xm, xs, lo, hi), run, thetas = latent_setup
    bad = NaNGradRBF(input="z", n_centres=20, seed=0).fit([run])
    grid = Latent3DOptimiser(eps_theta=0.3, solver="grid").setup(bad, curve, dec, xm, xs, lo, hi)
    opt = Latent3DOptimiser(eps_theta=0.3).setup(bad, curve, dec, xm, xs, lo, hi)
    for gh, zh, th_prev in _latent_steps(run, thetas, 3, seed=6):
        z, theta, info = opt.step(gh, zh, th_prev)
        z_g, theta_g, _ = grid.step(gh, zh, th_prev)
        assert info["fallback_used"] and theta == theta_g
        np.testing.assert_array_equal(z, z_g)
        assert info["tube_distance"] < 1e-9


def test_latent_nlp_stalled_at_its_start_gets_a_new_solver_and_a_second_try(latent_setup):
    """An NLP that stops where it started ("Search_Direction_Becomes_Too_Small", no progress: what every
    step after a failed qpOASES QP did, its hot start broken) is replaced by a new solver, which solves
    the step once more from the grid parabola's vertex; its answer is used and the status says so."""
    model, curve, (dec, xm, xs, lo, hi), run, thetas = latent_setup
    opt = Latent3DOptimiser(eps_theta=0.3, tube_radius=0.1).setup(model, curve, dec, xm, xs, lo, hi)

    class Stalled:  # returns its start, as the stalled solver did (the interface of its BufferedCall)
        def call(self, x0, p):
            self.x0 = np.asarray(x0, float)
            f = float(opt.eval_(self.x0, p)[0]) * float(p[1])
            return [self.x0, np.array([f])]

        def stats(self):
            return {"success": False, "return_status": "Search_Direction_Becomes_Too_Small", "iter_count": 1}

    for n, (gh, zh, th_prev) in enumerate(_latent_steps(run, thetas, 8, seed=7)):
        opt._nlp_call = Stalled()
        z, theta, info = opt.step(gh, zh, th_prev)
        assert opt.rebuilds_ == n + 1 and not isinstance(opt._nlp_call, Stalled)
        assert "new solver, again from s=" in info["status"] and not info["fallback_used"]
        assert info["objective"] <= info["grid_objective"] + 1e-12
        assert info["objective"] <= opt.dense_search(gh, zh, th_prev)[2] * (1 + 1e-6) + 1e-12


def test_latent_optimiser_prints_nothing(latent_setup, capfd):
    """qpOASES prints its licence banner from C whenever a solver's memory is made: at construction and
    again for the buffered call's own memory, and on a rebuild. None of it may reach the run's output."""
    model, curve, (dec, xm, xs, lo, hi), run, thetas = latent_setup
    opt = Latent3DOptimiser(eps_theta=0.3, tube_radius=0.1, qpsol="qpoases").setup(
        model, curve, dec, xm, xs, lo, hi)
    for gh, zh, th_prev in _latent_steps(run, thetas, 3, seed=8):
        assert opt.step(gh, zh, th_prev)[2]["success"]
    opt._new_solver()  # what a stalled qpOASES step does
    opt.step(gh, zh, th_prev)
    out = capfd.readouterr()
    assert "qpOASES" not in out.out + out.err


def test_latent_bad_setup_raises(latent_setup):
    model, curve, (dec, xm, xs, lo, hi), _, _ = latent_setup
    with pytest.raises(DataError):
        Latent3DOptimiser().setup(model, curve, dec, xm[:5], xs, lo, hi)
    with pytest.raises(DataError):
        Latent3DOptimiser().setup(model, curve, dec, xm, xs, hi, lo - 1)
    with pytest.raises(ConfigError):
        Latent3DOptimiser().setup(TimeDelayRBF(), curve, dec, xm, xs, lo, hi)


@pytest.mark.parametrize("order", [1, 3])
def test_other_orders_step(order):
    runs = phase_runs(n_runs=2, T=200, seed=2)
    model = TimeDelayRBF(order=order, n_centres=20, seed=0).fit(runs)
    opt = PhaseOptimiser(eps_theta=0.3).setup(model)
    g, th = runs[0]
    t = 50
    gh = np.concatenate([g[t - k] for k in range(order)])
    theta, info = opt.step(gh, th[t - 1 :: -1][: max(1, order - 1)])
    assert th[t - 1] < theta <= th[t - 1] + 0.3 + 1e-12 and info["success"]
    u = np.concatenate([[theta], th[t - 1 :: -1][: order - 1]])
    w = model.predict(gh, u)
    assert info["objective"] == pytest.approx(float(np.sum(w**2)), rel=1e-9)
    # the latent optimiser with order 1 needs no past latent point
    curve = latent_curve(0)
    lruns, lth = latent_runs(curve, n_runs=2, T=200, seed=2)
    lmodel = TimeDelayRBF(order=order, n_centres=20, input="z", seed=0).fit(lruns)
    lopt = Latent3DOptimiser(eps_theta=0.3).setup(lmodel, curve, *latent_problem(curve))
    gl, zl = lruns[0]
    z_hist = np.concatenate([zl[t - 1 - k] for k in range(order - 1)]) if order > 1 else np.zeros(0)
    z, theta, info = lopt.step(np.concatenate([gl[t - k] for k in range(order)]), z_hist, lth[0][t - 1])
    assert info["success"] and info["tube_distance"] <= 0.1 + 1e-6


@pytest.mark.skipif(shutil.which("gcc") is None, reason="compile=True needs a C compiler")
def test_compiled_phase_optimiser_gives_the_same_answer(phase_setup, tmp_path, monkeypatch):
    model, run = phase_setup
    monkeypatch.chdir(tmp_path)
    plain = PhaseOptimiser(eps_theta=0.5).setup(model)
    jit = PhaseOptimiser(eps_theta=0.5, compile=True).setup(model)
    assert list(tmp_path.iterdir()) == []  # CasADi's C files and objects go to a temporary folder
    for gh, thh in _phase_steps(run, 5, seed=7):
        th_p, info_p = plain.step(gh, thh)
        th_j, info_j = jit.step(gh, thh)
        assert info_j["success"]
        assert info_j["objective"] == pytest.approx(info_p["objective"], rel=1e-6, abs=1e-12)
        assert th_j == pytest.approx(th_p, abs=1e-4)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="compile=True needs a C compiler")
def test_the_compile_folder_goes_when_the_process_ends(tmp_path):
    """Each compiling process gets its own folder for CasADi's files, and removes it when it exits."""
    import subprocess
    import sys

    code = ("import casadi\n"
            "from hoapexp.regen.optimise.nlp import compiling, jit_options, _jit_dir\n"
            "x = casadi.SX.sym('x')\n"
            "with compiling(True):\n"
            "    f = casadi.Function('f', [x], [x ** 2], jit_options(True))\n"
            "assert float(f(3.0)) == 9.0\n"
            "import os; assert os.path.isdir(_jit_dir())\n"
            "print(_jit_dir())\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    folder = r.stdout.strip().splitlines()[-1]
    assert "hoapexp_jit_" in folder and not os.path.exists(folder)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="compile=True needs a C compiler")
def test_compiled_horizon_objective_of_an_arx_model_is_the_same(tmp_path, monkeypatch):
    """The horizon objective of an RBF-ARX F is dense MX products, through CasADi's BLAS plugin where it has
    one (hoapexp.regen.model.products.blas_plugin): compiled, the generated code calls dgemm_ and must link
    CasADi's OpenBLAS (an unresolved symbol would kill the process at load). Same values, same answers."""
    from hoapexp.regen.model.synthetic import servo_phase_runs

    monkeypatch.chdir(tmp_path)
    runs = servo_phase_runs(n_runs=3, T=300, seed=1)
    model = TimeDelayRBF(order=3, n_centres=8, form="rbf_arx", ridge=1e-3, seed=0).fit(runs)
    kw = dict(eps_theta=0.2, terms=[Predicted("gyro", (1.0, 2.0, 4.0))], horizon=5)
    plain = PhaseOptimiser(**kw).setup(model, rollout_step=0.05)
    jit = PhaseOptimiser(**kw, compile=True).setup(model, rollout_step=0.05)
    g, th = runs[0]
    for t in (40, 120, 250):
        gh = np.concatenate([g[t - i] for i in range(3)])
        thh = th[t - 1 :: -1][:2]
        p = plain._params(gh, thh)
        np.testing.assert_allclose(np.asarray(jit.grid_fn_(p)[0]), np.asarray(plain.grid_fn_(p)[0]),
                                   rtol=1e-10)
        th_p, info_p = plain.step(gh, thh)
        th_j, info_j = jit.step(gh, thh)
        assert info_j["success"] and info_j["objective"] == pytest.approx(info_p["objective"], rel=1e-8)
        assert th_j == pytest.approx(th_p, abs=1e-6)


def test_blas_products_equal_the_reference_kernel(monkeypatch):
    """F's dense MX form with CasADi's BLAS products (the default where CasADi has the plugin) gives the
    reference kernel's numbers to rounding, in both forms; without the plugin it falls back."""
    from hoapexp.regen.model import products
    from hoapexp.regen.model.synthetic import servo_phase_runs
    from hoapexp.regen.optimise import nlp as nlp_options

    runs = servo_phase_runs(n_runs=2, T=200, seed=2)
    rng = np.random.default_rng(0)
    for form in ("rbf", "rbf_arx"):
        model = TimeDelayRBF(order=2, n_centres=8, form=form, seed=0).fit(runs)
        G = rng.normal(size=(model.state_dim * 2, 7))
        U = rng.normal(size=(model.u_dim, 7))
        monkeypatch.setattr(products, "_BLAS", [products.blas_plugin()])
        fast = np.asarray(model.to_casadi(dense=True, batch=7)(G, U))
        monkeypatch.setattr(products, "_BLAS", [None])
        ref = np.asarray(model.to_casadi(dense=True, batch=7)(G, U))
        np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(ref, model.predict_batch(G.T, U.T).T, rtol=1e-10, atol=1e-12)
    assert nlp_options.jit_options(False) == {}


def test_phase_horizon_weights_count_on_their_own_steps():
    """A Predicted term's steps (6, 3, 1) with horizon 6: roll over all six predicted readings, pitch over
    the first three, yaw over the first only, in the dense rollout (the grid's and the NLP's) and the scalar
    SX one alike; the NLP's answer is the interval's best; bad values are named."""
    runs = phase_runs(n_runs=4, T=300, eps_theta=0.3, seed=1)
    model = TimeDelayRBF(order=2, seed=0).fit(runs)
    H, step, lam, n = 6, 0.05, np.array([1.0, 2.0, 0.5]), (6, 3, 1)
    opt = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam), steps=list(n))], horizon=H)
    opt.setup(model, rollout_step=step)
    scalar = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam), steps=n)], horizon=H,
                            dense_rollout=False, solver="grid").setup(model, rollout_step=step)
    plain = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam))], horizon=H).setup(
        model, rollout_step=step)
    g, th = runs[0]
    for t in (20, 150, 260):
        gh, thh = np.concatenate([g[t], g[t - 1]]), np.array([th[t - 1]])
        cand = thh[0] + 0.2 * np.array([0.1, 0.5, 1.0])
        want, full = [], []
        for c in cand:
            G, prev, cur, total, total_all = gh.copy(), th[t - 1], c, 0.0, 0.0
            for h in range(H):
                w = model.predict(G, np.array([cur, prev]))
                weights = np.array([lam[i] if h < n[i] else 0.0 for i in range(3)])
                total += float(weights @ (w * w))
                total_all += float(lam @ (w * w))
                G, prev, cur = np.concatenate([w, G[:3]]), cur, cur + step
            want.append(total)
            full.append(total_all)
        np.testing.assert_allclose(opt.objective(gh, thh, cand), want, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(scalar.objective(gh, thh, cand), want, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(plain.objective(gh, thh, cand), full, rtol=1e-10, atol=1e-14)
        assert not np.allclose(want, full)
        _, info = opt.step(gh, thh)
        assert info["objective"] <= opt.dense_search(gh, thh)[1] * (1 + 1e-6) + 1e-14
    # the steps are checked against the optimiser's horizon when it is set up with the term
    for bad in ([6, 3], [6, 3, 7], [6, 3, 0], [6, 3, 1.5], [6, 3, True], "6"):
        with pytest.raises(ConfigError, match="config 'steps'"):
            PhaseOptimiser(terms=[Predicted("gyro", tuple(lam), steps=bad)], horizon=H).setup(
                model, rollout_step=step)


@pytest.mark.parametrize("order,shift,rich", [(2, 0.0, False), (3, 0.04, False), (2, 0.02, True)])
def test_phase_horizon_objective_is_the_rolled_out_model(order, shift, rich):
    """horizon H: the objective is sum_h Gamma of F rolled out H steps (theta_t, then the rollout step;
    predictions fed back as the newest gyro, or with rich=True the newest whole sensory state [gyro,
    tilt], Gamma on its gyro part), the model's past phases carrying history_shift; and the answer is
    still the interval's best."""
    from hoapexp.regen.control.optimised import ShiftedPhaseModel
    from hoapexp.regen.model.synthetic import tilt_phase_runs

    if rich:
        runs = tilt_phase_runs(n_runs=4, T=300, eps_theta=0.3, seed=1)
        model = TimeDelayRBF(order=order, seed=0, sensors=["gyro", "tilt"]).fit(runs)
    else:
        runs = phase_runs(n_runs=4, T=300, eps_theta=0.3, seed=1)
        model = TimeDelayRBF(order=order, seed=0).fit(runs)
    ns = model.state_dim
    H, step, lam = 6, 0.05, np.array([1.0, 2.0, 0.5])
    opt = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam))], horizon=H)
    opt.setup(ShiftedPhaseModel(model, shift), rollout_step=step, history_shift=shift)
    scalar = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam))], horizon=H,
                            dense_rollout=False, solver="grid")
    scalar.setup(ShiftedPhaseModel(model, shift), rollout_step=step, history_shift=shift)
    rng = np.random.default_rng(3)
    g, th = runs[0]
    for t in rng.integers(order, len(g), size=8):
        gh = np.concatenate([g[t - i] for i in range(order)])
        true_past = [th[t - 1 - i] for i in range(order - 1)]  # theta_{t-1}, ... as the model saw them
        thh = np.array(true_past) + shift  # the optimiser's coordinates (the policy adds the floor)
        cand = thh[0] + 0.2 * np.array([0.1, 0.5, 1.0])
        want = []
        for c in cand:
            G, us, total, cur = gh.copy(), list(true_past), 0.0, c
            for _ in range(H):
                w = model.predict(G, np.array([cur, *us[: order - 1]]))
                total += float(lam @ (w[:3] * w[:3]))
                G = np.concatenate([w, G[:-ns]])
                us = [cur, *us]
                cur = cur + step
            want.append(total)
        np.testing.assert_allclose(opt.objective(gh, thh, cand), want, rtol=1e-10, atol=1e-14)
        # the coarse grid is one batched rollout (N columns at once): the same values
        grid = np.asarray(opt.grid_fn_(opt._params(gh, thh))[0]).ravel()
        np.testing.assert_allclose(grid, opt.objective(gh, thh, thh[0] + 0.2 * opt.grid_s_), rtol=1e-10)
        # and the scalar SX rollout (the benchmark's reference) is the same objective
        np.testing.assert_allclose(scalar.objective(gh, thh, cand), want, rtol=1e-10, atol=1e-14)
        theta, info = opt.step(gh, thh)
        _, f_dense = opt.dense_search(gh, thh)
        assert info["objective"] <= f_dense * (1 + 1e-6) + 1e-14
    with pytest.raises(ConfigError, match="config 'horizon'.*rollout_step"):
        PhaseOptimiser(horizon=3).setup(model)
    with pytest.raises(ConfigError, match="config 'horizon'"):
        PhaseOptimiser(horizon=0)
    with pytest.raises(ConfigError, match="config 'dense_rollout'"):
        PhaseOptimiser(dense_rollout="yes")


def test_held_rate_rollout_keeps_the_candidates_own_step():
    """rollout_rate="held": the horizon's later steps advance by theta_t - theta_{t-1} (the true step, the
    history shift counted back in), not by the nominal step."""
    from hoapexp.regen.control.optimised import ShiftedPhaseModel

    order, shift, H, nominal = 3, 0.03, 5, 0.05
    runs = phase_runs(n_runs=3, T=300, eps_theta=0.3, seed=4)
    model = TimeDelayRBF(order=order, seed=0).fit(runs)
    opt = PhaseOptimiser(eps_theta=0.2, horizon=H, rollout_rate="held")
    opt.setup(ShiftedPhaseModel(model, shift), rollout_step=nominal, history_shift=shift)
    g, th = runs[0]
    t = 120
    gh = np.concatenate([g[t - i] for i in range(order)])
    true_past = [th[t - 1 - i] for i in range(order - 1)]
    thh = np.array(true_past) + shift
    cand = thh[0] + 0.2 * np.array([0.05, 0.5, 1.0])
    want = []
    for c in cand:
        step = c - true_past[0]
        G, us, total, cur = gh.copy(), list(true_past), 0.0, c
        for _ in range(H):
            w = model.predict(G, np.array([cur, *us[: order - 1]]))
            total += float(w[:3] @ w[:3])
            G, us, cur = np.concatenate([w, G[:-3]]), [cur, *us], cur + step
        want.append(total)
    np.testing.assert_allclose(opt.objective(gh, thh, cand), want, rtol=1e-10, atol=1e-14)
    nominal_opt = PhaseOptimiser(eps_theta=0.2, horizon=H)
    nominal_opt.setup(ShiftedPhaseModel(model, shift), rollout_step=nominal, history_shift=shift)
    assert not np.allclose(nominal_opt.objective(gh, thh, cand), want, rtol=1e-6)  # a different objective
    theta, info = opt.step(gh, thh)
    assert info["objective"] <= opt.dense_search(gh, thh)[1] * (1 + 1e-6) + 1e-14
    with pytest.raises(ConfigError, match="config 'rollout_rate'"):
        PhaseOptimiser(rollout_rate="fast")


def test_latent_with_a_sensory_state_scores_the_predicted_gyro():
    """sensors=[gyro, tilt] with input z: the latent optimiser takes (5*order,) states and its Gamma is on
    the gyro part of F's prediction."""
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=4)
    runs = [(np.concatenate([g, np.cumsum(0.1 * g[:, :2], axis=0)], axis=1), z) for g, z in runs]
    model = TimeDelayRBF(input="z", n_centres=20, seed=0, sensors=["gyro", "tilt"]).fit(runs[:2])
    opt = Latent3DOptimiser(eps_theta=0.3).setup(model, curve, *latent_problem(curve))
    assert opt.sensors_ == ("gyro", "tilt")
    (x, zs), th = runs[2], thetas[2]
    for t in (40, 90, 150):
        gh, zh = np.concatenate([x[t], x[t - 1]]), zs[t - 1]
        z, theta, info = opt.step(gh, zh, th[t - 1])
        assert info["success"] and th[t - 1] < theta <= th[t - 1] + 0.3 + 1e-12
        w = model.predict(gh, np.concatenate([z, zh]))
        assert info["objective"] == pytest.approx(float(np.sum(w[:3] ** 2)), rel=1e-7)
    with pytest.raises(DataError, match="5\\*order"):
        opt.step(np.zeros(6), zs[0], 0.0)


def test_phase_horizon_objective_of_an_ensemble_averages_the_members_rollouts():
    """ensemble=3: F is the members' mean (its CasADi twin too), and the horizon objective is the mean of
    each member's own rolled-out cost, not the cost of the mean's rollout."""
    from hoapexp.regen.control.optimised import ShiftedPhaseModel
    from hoapexp.regen.model.synthetic import tilt_phase_runs

    runs = tilt_phase_runs(n_runs=3, T=250, eps_theta=0.3, seed=2)
    model = TimeDelayRBF(order=2, n_centres=30, seed=0, sensors=["gyro", "tilt"], ensemble=3).fit(runs)
    members = model.member_models()
    assert len(members) == 3 and len({id(m) for m in members}) == 3
    g0, u0 = runs[0][0][5:7][::-1].ravel(), runs[0][1][5:7][::-1]
    want = np.mean([m.predict(g0, u0) for m in members], axis=0)
    np.testing.assert_allclose(model.predict(g0, u0), want, atol=1e-12)
    np.testing.assert_allclose(np.asarray(model.to_casadi()(g0, u0)).ravel(), want, atol=1e-10)
    H, step, lam, shift = 4, 0.05, np.array([1.0, 2.0, 4.0]), 0.02
    opt = PhaseOptimiser(eps_theta=0.2, terms=[Predicted("gyro", tuple(lam))], horizon=H)
    opt.setup(ShiftedPhaseModel(model, shift), rollout_step=step, history_shift=shift)
    x, th = runs[1]
    for t in (40, 120):
        gh = np.concatenate([x[t], x[t - 1]])
        thh = np.array([th[t - 1]]) + shift
        cand = thh[0] + 0.2 * np.array([0.2, 0.9])
        want = []
        for c in cand:
            costs = []
            for m in members:
                G, prev, total, cur = gh.copy(), th[t - 1], 0.0, c
                for _ in range(H):
                    w = m.predict(G, np.array([cur, prev]))
                    total += float(lam @ (w[:3] * w[:3]))
                    G = np.concatenate([w, G[:-5]])
                    prev, cur = cur, cur + step
                costs.append(total)
            want.append(np.mean(costs))
        np.testing.assert_allclose(opt.objective(gh, thh, cand), want, rtol=1e-10)
        grid = np.asarray(opt.grid_fn_(opt._params(gh, thh))[0]).ravel()
        np.testing.assert_allclose(grid, opt.objective(gh, thh, thh[0] + 0.2 * opt.grid_s_), rtol=1e-10)
        theta, info = opt.step(gh, thh)
        assert info["objective"] <= opt.dense_search(gh, thh)[1] * (1 + 1e-6) + 1e-14
    with pytest.raises(ConfigError, match="sensorimotor.ensemble"):
        TimeDelayRBF(ensemble=0).check_params()


@pytest.mark.parametrize("rate,ensemble", [("nominal", 1), ("held", 1), ("held", 2)])
def test_nlp_gradient_is_the_objectives_derivative_and_the_grid_scores_the_same_objective(rate, ensemble):
    """sqpmethod gets its gradient from jac_fg: for a dense rollout the models' written-out forward
    derivatives, plus CasADi's for the rate and lag costs. It equals central differences of the objective
    the grid and the dense check score; and the grid (a batched rollout of each ensemble member) counts
    the rate and lag costs once, as the NLP does (it once counted them per member, on top)."""
    from hoapexp.regen.control.optimised import ShiftedPhaseModel

    runs = phase_runs(n_runs=3, T=250, eps_theta=0.3, seed=6)
    model = TimeDelayRBF(order=3, n_centres=20, seed=0, form="rbf_arx", ensemble=ensemble).fit(runs)
    shift, step = 0.02, 0.05
    gamma = Predicted("gyro", (1.0, 2.0, 4.0))
    # the lag that costs the weight: 2 nominal steps = 0.1 rad
    terms = [gamma, Rate(0.5), Lag(2.0, steps=2.0), RateChange(1.5)]
    opt = PhaseOptimiser(eps_theta=0.2, terms=terms, horizon=4, rollout_rate=rate)
    opt.setup(ShiftedPhaseModel(model, shift), rollout_step=step, history_shift=shift)
    # order 3: the last step comes from the phase history; the reference is the step's one value
    assert opt.reads == ("reference",) and opt.n_extra == 1
    plain = PhaseOptimiser(eps_theta=0.2, terms=[gamma], horizon=4, rollout_rate=rate)
    plain.setup(ShiftedPhaseModel(model, shift), rollout_step=step, history_shift=shift)
    assert plain.reads == () and plain.n_extra == 0
    jac = opt.nlp_.get_function("nlp_jac_fg")
    g, th = runs[1]
    for t in (60, 170):
        gh = np.concatenate([g[t - i] for i in range(3)])
        thh = np.array([th[t - 1], th[t - 2]]) + shift
        extra = [th[t - 1] + 0.07]
        p = opt._params(gh, thh, extra)
        s_grid = opt.grid_s_
        grid = np.asarray(opt.grid_fn_(p)[0]).ravel()
        cand = thh[0] + 0.2 * s_grid
        np.testing.assert_allclose(grid, opt.objective(gh, thh, cand, extra), rtol=1e-10)
        # the rate, lag and rate-change costs, once: the plain rollout's Gamma plus them
        r = (shift + 0.2 * s_grid) / step - 1.0
        lag = 2.0 * ((extra[0] - cand) / 0.1) ** 2
        change = 1.5 * ((cand - th[t - 1] - (th[t - 1] - th[t - 2])) / step) ** 2  # true steps
        np.testing.assert_allclose(grid, plain.objective(gh, thh, cand) + 0.5 * r**2 + lag + change,
                                   rtol=1e-10)
        p[1] = 1.7  # the objective's scale, as a solve sets it
        for s in (0.1, 0.45, 0.9):
            f, df = (float(v) for v in jac(s, p)[:2])
            h = 1e-6
            central = (float(opt.gamma_(s + h, p)) - float(opt.gamma_(s - h, p))) / (2 * h) * 1.7
            assert f == pytest.approx(float(opt.gamma_(s, p)) * 1.7, rel=1e-10)
            assert df == pytest.approx(central, rel=1e-6, abs=1e-9)
        theta, info = opt.step(gh, thh, extra)
        assert info["success"]
        assert info["objective"] <= opt.dense_search(gh, thh, extra)[1] * (1 + 1e-6) + 1e-14


def test_rate_change_cost_takes_the_last_step_from_extra_without_two_past_phases():
    """RateChange needs the last phase step theta_{t-1} - theta_{t-2}: the phase optimiser reads it from its
    theta history where F's order (>= 3) keeps theta_{t-2}, else (and the latent optimiser always) as the
    step's "prev_step" value, after the lag's "reference". Bad settings stop at construction or setup."""
    with pytest.raises(ConfigError, match="config 'weight'"):
        RateChange(-1.0)
    runs = phase_runs(n_runs=2, T=200, seed=2)
    model = TimeDelayRBF(order=2, n_centres=20, seed=0).fit(runs)
    gamma, step = Predicted("gyro", (1.0, 2.0, 4.0)), 0.05
    with pytest.raises(ConfigError, match="rollout_step"):  # a phase term has no scale without it
        PhaseOptimiser(eps_theta=0.2, terms=[gamma, RateChange(1.0)]).setup(model)
    plain = PhaseOptimiser(eps_theta=0.2, terms=[gamma]).setup(model, rollout_step=step)
    change = PhaseOptimiser(eps_theta=0.2, terms=[gamma, RateChange(1.5)]).setup(model, rollout_step=step)
    both = PhaseOptimiser(eps_theta=0.2, terms=[gamma, RateChange(1.5), Lag(2.0, steps=4.0)]).setup(
        model, rollout_step=step)
    assert change.reads == ("prev_step",) and change.n_extra == 1
    assert both.reads == ("reference", "prev_step") and both.n_extra == 2
    g, th = runs[0]
    t = 80
    gh, thh = np.concatenate([g[t], g[t - 1]]), np.array([th[t - 1]])
    cand = thh[0] + 0.2 * np.array([0.1, 0.5, 1.0])
    prev, ref = 0.06, thh[0] + 0.08
    base = plain.objective(gh, thh, cand)
    want = base + 1.5 * ((cand - thh[0] - prev) / step) ** 2
    np.testing.assert_allclose(change.objective(gh, thh, cand, [prev]), want, rtol=1e-10)
    np.testing.assert_allclose(both.objective(gh, thh, cand, [ref, prev]),
                               want + 2.0 * ((ref - cand) / (4.0 * step)) ** 2, rtol=1e-10)
    theta, info = change.step(gh, thh, [prev])
    assert info["success"]
    assert info["objective"] <= change.dense_search(gh, thh, [prev])[1] * (1 + 1e-6) + 1e-14
    with pytest.raises(DataError, match="extra"):
        change.step(gh, thh)
    # order 3: theta_{t-2} is in the history, so no per-step value
    model3 = TimeDelayRBF(order=3, n_centres=20, seed=0).fit(runs)
    opt3 = PhaseOptimiser(eps_theta=0.2, terms=[gamma, RateChange(1.5)]).setup(model3, rollout_step=step)
    assert opt3.reads == () and opt3.n_extra == 0
    # the latent optimiser keeps no phase history: "prev_step" comes per step, whatever F's order
    curve = latent_curve(0)
    lruns, lth = latent_runs(curve, n_runs=2, T=200, seed=2)
    lmodel = TimeDelayRBF(input="z", order=3, n_centres=20, seed=0).fit(lruns)
    lplain = Latent3DOptimiser(eps_theta=0.3, terms=[gamma]).setup(
        lmodel, curve, *latent_problem(curve), rollout_step=step)
    lopt = Latent3DOptimiser(eps_theta=0.3, terms=[gamma, RateChange(1.5)]).setup(
        lmodel, curve, *latent_problem(curve), rollout_step=step)
    assert lopt.reads == ("prev_step",) and lopt.n_extra == 1
    gl, zl = lruns[0]
    gh, zh = np.concatenate([gl[t], gl[t - 1], gl[t - 2]]), np.concatenate([zl[t - 1], zl[t - 2]])
    xs = np.array([0.2, -0.1, 0.3, 0.4])
    got = float(lopt.eval_(xs, lopt._params(gh, zh, lth[0][t - 1], [prev]))[0])
    want = float(lplain.eval_(xs, lplain._params(gh, zh, lth[0][t - 1]))[0])
    want += 1.5 * ((0.3 * 0.4 - prev) / step) ** 2  # the step theta_t - theta_{t-1} is eps * s
    assert got == pytest.approx(want, rel=1e-12)
    with pytest.raises(DataError, match="extra"):
        lopt.step(gh, zh, lth[0][t - 1])


def test_buffered_call_equals_the_ordinary_call():
    """BufferedCall evaluates on bound arrays: the same numbers as an ordinary call, a scalar fills an
    input, and the next call overwrites the outputs it returned."""
    from hoapexp.regen.optimise.nlp import BufferedCall

    x, p = casadi.MX.sym("x", 3), casadi.MX.sym("p")
    f = casadi.Function("f", [x, p], [x * p, casadi.sumsqr(x) + p])
    call = BufferedCall(f)
    a, b = call.call(np.array([1.0, 2.0, 3.0]), 2.0)
    np.testing.assert_array_equal(a, [2.0, 4.0, 6.0])
    assert b[0] == 16.0
    out = call.call(1.0, -1.0)[0]
    assert out is a and np.array_equal(a, [-1.0, -1.0, -1.0])
    assert isinstance(call.stats(), dict)


def test_compile_needs_gcc(monkeypatch):
    """compile=true without a C compiler stops at construction, saying what to do (not deep in CasADi)."""
    import shutil

    from hoapexp.errors import ConfigError
    from hoapexp.regen.optimise.latent import Latent3DOptimiser
    from hoapexp.regen.optimise.phase import PhaseOptimiser

    monkeypatch.setattr(shutil, "which", lambda name: None)
    for cls in (PhaseOptimiser, Latent3DOptimiser):
        with pytest.raises(ConfigError, match="config 'compile'.*gcc"):
            cls(compile=True)
        cls(compile=False)
    with pytest.raises(ConfigError, match="config 'compile'"):
        PhaseOptimiser(compile="yes")


@pytest.mark.parametrize("rich", [False, True])
def test_latent_horizon_objective_is_the_rolled_out_model(rich):
    """optimiser.horizon H > 1 for latent3d: Gamma summed over F rolled out H steps, z_t first, then the
    curve at the rollout step with z_t's offset from the curve held, each prediction fed back as the newest
    state (Gamma on its gyro part); the step still beats the on-curve dense grid and keeps to the tube."""
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=4)
    sensors = ["gyro"]
    if rich:
        runs = [(np.concatenate([g, np.cumsum(0.1 * g[:, :2], axis=0)], axis=1), z) for g, z in runs]
        sensors = ["gyro", "tilt"]
    model = TimeDelayRBF(input="z", order=3, n_centres=20, seed=0, sensors=sensors).fit(runs[:2])
    ns, H, step, lam, r = model.state_dim, 4, 0.07, np.array([1.0, 2.0, 0.5]), 0.05
    opt = Latent3DOptimiser(eps_theta=0.3, tube_radius=r, terms=[Predicted("gyro", tuple(lam))], horizon=H)
    opt.setup(model, curve, *latent_problem(curve), rollout_step=step)
    one = Latent3DOptimiser(eps_theta=0.3, tube_radius=r, terms=[Predicted("gyro", tuple(lam))]).setup(
        model, curve, *latent_problem(curve))
    (x, zs), th = runs[2], thetas[2]
    rng = np.random.default_rng(1)
    for t in (40, 90, 150):
        gh, zh = np.concatenate([x[t], x[t - 1], x[t - 2]]), np.concatenate([zs[t - 1], zs[t - 2]])
        e, s = rng.uniform(-0.5, 0.5, 3), 0.6
        theta = th[t - 1] + 0.3 * s
        want, G, Z, cur = 0.0, gh.copy(), [zs[t - 1], zs[t - 2]], theta
        for _ in range(H):
            zk = curve_numpy(curve, cur)[0] + r * e
            w = model.predict(G, np.concatenate([zk, *Z[:2]]))
            want += float(lam @ (w[:3] * w[:3]))
            G, Z, cur = np.concatenate([w, G[:-ns]]), [zk, *Z], cur + step
        p = opt._params(gh, zh, th[t - 1])
        got = float(opt.eval_(np.concatenate([e, [s]]), p)[0])
        assert got == pytest.approx(want, rel=1e-10)
        assert float(one.eval_(np.concatenate([e, [s]]), p)[0]) != pytest.approx(want, rel=1e-6)
        z, theta_t, info = opt.step(gh, zh, th[t - 1])
        assert info["success"] and info["objective"] <= opt.dense_search(gh, zh, th[t - 1])[2] * (1 + 1e-9)
        assert info["tube_distance"] <= r + 1e-6 and info["joint_violation"] <= 1e-6
    with pytest.raises(ConfigError, match="config 'horizon'"):
        Latent3DOptimiser(horizon=0)
    with pytest.raises(ConfigError, match="config 'horizon'"):
        Latent3DOptimiser(horizon=2).setup(model, curve, *latent_problem(curve), rollout_step=float("nan"))


@pytest.mark.parametrize("horizon", [1, 3])
def test_latent_lag_cost_adds_the_pull_to_the_schedule(horizon):
    """A Lag term (regen.cost.latent3d.lag): Gamma + weight * ((theta_ref - theta_t) / (steps *
    rollout_step))^2 in the NLP's objective and in the grids (the step's extra is theta_ref); without the
    extra the step refuses."""
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=4)
    model = TimeDelayRBF(input="z", n_centres=20, seed=0).fit(runs[:2])
    kw = dict(eps_theta=0.3, tube_radius=0.05, horizon=horizon)
    plain = Latent3DOptimiser(**kw).setup(model, curve, *latent_problem(curve), rollout_step=0.05)
    # 8 nominal steps of 0.05: a lag of 0.4 rad costs the weight
    lagged = Latent3DOptimiser(**kw, terms=[Predicted("gyro", (1.0, 1.0, 1.0)), Lag(2.0, steps=8.0)])
    lagged.setup(model, curve, *latent_problem(curve), rollout_step=0.05)
    assert lagged.reads == ("reference",) and lagged.n_extra == 1 and plain.n_extra == 0
    (x, zs), th = runs[2], thetas[2]
    t = 90
    gh, zh, ref = np.concatenate([x[t], x[t - 1]]), zs[t - 1], th[t - 1] + 0.25
    xs = np.array([0.2, -0.1, 0.3, 0.4])
    p0, p1 = plain._params(gh, zh, th[t - 1]), lagged._params(gh, zh, th[t - 1], [ref])
    want = float(plain.eval_(xs, p0)[0]) + 2.0 * ((ref - th[t - 1] - 0.12) / 0.4) ** 2
    assert float(lagged.eval_(xs, p1)[0]) == pytest.approx(want, rel=1e-12)
    grid = np.asarray(lagged.grid_fn_(p1)[0]).ravel()
    on_curve = [float(lagged.eval_(np.array([0, 0, 0, s]), p1)[0]) for s in lagged.grid_s_]
    np.testing.assert_allclose(grid, on_curve, rtol=1e-10)
    z, theta, info = lagged.step(gh, zh, th[t - 1], [ref])
    best = lagged.dense_search(gh, zh, th[t - 1], [ref])[2]
    assert info["success"] and info["objective"] <= best * (1 + 1e-9)
    with pytest.raises(DataError, match="extra"):
        lagged.step(gh, zh, th[t - 1])


@pytest.mark.skipif(shutil.which("gcc") is None, reason="compile=True needs a C compiler")
def test_compiled_latent_horizon_optimiser_gives_the_same_answer(tmp_path, monkeypatch):
    """optimiser.compile for latent3d with a horizon (walk_opt): the grid and the NLP compiled with gcc,
    an RBF-ARX F (dense products through CasADi's BLAS, linked into the compiled code), a lag cost. Same grid
    values, same answers, no C files left in the working directory."""
    monkeypatch.chdir(tmp_path)
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=4)
    model = TimeDelayRBF(input="z", order=3, n_centres=12, form="rbf_arx", ridge=1e-3, seed=0).fit(runs[:2])
    kw = dict(eps_theta=0.3, tube_radius=0.05, horizon=4, hessian="limited-memory", tol=1e-6,
              terms=[Predicted("gyro", (1.0, 1.0, 1.0)), Lag(1.0, steps=10.0)])  # 10 x 0.05: a lag of 0.5
    plain = Latent3DOptimiser(**kw).setup(model, curve, *latent_problem(curve), rollout_step=0.05)
    jit = Latent3DOptimiser(**kw, compile=True).setup(model, curve, *latent_problem(curve), rollout_step=0.05)
    assert list(tmp_path.iterdir()) == []
    (x, zs), th = runs[2], thetas[2]
    for t in (40, 90, 150):
        gh, zh = np.concatenate([x[t], x[t - 1], x[t - 2]]), np.concatenate([zs[t - 1], zs[t - 2]])
        ref = [th[t - 1] + 0.2]
        p = plain._params(gh, zh, th[t - 1], ref)
        for a, b in zip(jit.grid_fn_(p), plain.grid_fn_(p), strict=True):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10, atol=1e-14)
        z_p, th_p, info_p = plain.step(gh, zh, th[t - 1], ref)
        z_j, th_j, info_j = jit.step(gh, zh, th[t - 1], ref)
        assert info_j["success"] and info_j["objective"] == pytest.approx(info_p["objective"], rel=1e-8)
        assert th_j == pytest.approx(th_p, abs=1e-6)
        np.testing.assert_allclose(z_j, z_p, atol=1e-6)


def test_latent_held_rollout_keeps_each_candidates_step():
    """rollout_rate "held" for latent3d (regen.speedup_latent): the rollout's later steps advance by theta_t's
    own step theta_t - theta_{t-1} (the policy's floor delta counted back in), not by the action's step."""
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=4)
    model = TimeDelayRBF(input="z", order=2, n_centres=20, seed=0).fit(runs[:2])
    H, r, lam, delta = 5, 0.05, np.array([1.0, 2.0, 0.5]), 0.04
    kw = dict(eps_theta=0.3, tube_radius=r, terms=[Predicted("gyro", tuple(lam))], horizon=H)
    held = Latent3DOptimiser(**kw, rollout_rate="held")
    held.setup(model, curve, *latent_problem(curve), rollout_step=0.07, history_shift=delta)
    nominal = Latent3DOptimiser(**kw).setup(model, curve, *latent_problem(curve), rollout_step=0.07,
                                             history_shift=delta)
    (x, zs), th = runs[2], thetas[2]
    t = 90
    gh, zh = np.concatenate([x[t], x[t - 1]]), zs[t - 1]
    e, s = np.array([0.3, -0.2, 0.1]), 0.7
    theta_prev = th[t - 1]
    theta = theta_prev + delta + 0.3 * s
    want, G, zp, cur = 0.0, gh.copy(), zs[t - 1], theta
    for _ in range(H):
        zk = curve_numpy(curve, cur)[0] + r * e
        w = model.predict(G, np.concatenate([zk, zp]))
        want += float(lam @ (w * w))
        G, zp, cur = np.concatenate([w, G[:3]]), zk, cur + (theta - theta_prev)
    p = held._params(gh, zh, theta_prev + delta)
    xs = np.concatenate([e, [s]])
    assert float(held.eval_(xs, p)[0]) == pytest.approx(want, rel=1e-10)
    assert float(nominal.eval_(xs, p)[0]) != pytest.approx(want, rel=1e-6)
    grid = np.asarray(held.grid_fn_(p)[0]).ravel()
    on_curve = [float(held.eval_(np.array([0, 0, 0, v]), p)[0]) for v in held.grid_s_]
    np.testing.assert_allclose(grid, on_curve, rtol=1e-10)
    with pytest.raises(ConfigError, match="config 'rollout_rate'"):
        Latent3DOptimiser(rollout_rate="fast")


@pytest.mark.parametrize("kind", ["phase", "latent3d"])
@pytest.mark.parametrize("horizon", [1, 3])
def test_predicted_terms_beyond_the_gyro_weigh_the_predicted_states_other_channels(kind, horizon):
    """With sensors [gyro, tilt] (5 values) a Predicted term on the gyro and one on the tilt weigh all 5:
    Gamma is then sum_i lambda_i w_i^2 over the predicted state's values (the gyro's, then the tilt's), in
    the one-step objective, the horizon rollout and the grid alike; a term on a channel F does not predict
    stops at setup, weights that do not fit their channel at construction."""
    from hoapexp.regen.model.synthetic import tilt_phase_runs

    lam = np.array([1.0, 2.0, 0.5, 3.0, 0.0])
    both = [Predicted("gyro", tuple(lam[:3])), Predicted("tilt", tuple(lam[3:]))]
    if kind == "phase":
        runs = tilt_phase_runs(n_runs=3, T=200, eps_theta=0.3, seed=1)
        model = TimeDelayRBF(order=2, seed=0, n_centres=20, sensors=["gyro", "tilt"]).fit(runs)
        make = lambda terms: PhaseOptimiser(eps_theta=0.2, terms=terms, horizon=horizon)  # noqa: E731
        setup = lambda o: o.setup(model, rollout_step=0.05)  # noqa: E731
    else:
        curve = latent_curve(0)
        runs, _ = latent_runs(curve, n_runs=3, T=200, seed=4)
        runs = [(np.concatenate([g, np.cumsum(0.1 * g[:, :2], axis=0)], axis=1), z) for g, z in runs]
        model = TimeDelayRBF(input="z", n_centres=20, seed=0, sensors=["gyro", "tilt"]).fit(runs)
        make = lambda terms: Latent3DOptimiser(eps_theta=0.3, terms=terms, horizon=horizon)  # noqa: E731
        setup = lambda o: o.setup(model, curve, *latent_problem(curve), rollout_step=0.05)  # noqa: E731
    opt = setup(make(both))
    gyro_only = setup(make(both[:1]))
    x, u = runs[0]
    t = 60
    gh = np.concatenate([x[t], x[t - 1]])
    if kind == "phase":
        thh = np.array([u[t - 1]])
        cand = thh[0] + 0.2 * np.array([0.2, 0.7])
        got, ref = opt.objective(gh, thh, cand), gyro_only.objective(gh, thh, cand)
        want = []
        for c in cand:
            G, past, cur, total = gh.copy(), [thh[0]], c, 0.0
            for _ in range(horizon):
                w = model.predict(G, np.array([cur, past[0]]))
                total += float(lam @ (w[:5] ** 2))
                G, past, cur = np.concatenate([w, G[:-5]]), [cur], cur + 0.05
            want.append(total)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-14)
        grid = np.asarray(opt.grid_fn_(opt._params(gh, thh))[0]).ravel()
        np.testing.assert_allclose(grid, opt.objective(gh, thh, thh[0] + 0.2 * opt.grid_s_), rtol=1e-10)
        assert np.all(got > ref)  # the tilt weight adds to the gyro's Gamma
    else:
        zh, th_prev = u[t - 1], 0.4
        # the objective at a point off the curve: a numpy rollout with the five weights
        e, s_ = np.array([0.3, -0.2, 0.4]), 0.6
        want, G, zp, cur = 0.0, gh.copy(), zh, th_prev + 0.3 * s_
        for _ in range(horizon):
            zk = curve_numpy(curve, cur)[0] + opt.tube_radius * e
            w = model.predict(G, np.concatenate([zk, zp]))
            want += float(lam @ (w[:5] ** 2))
            G, zp, cur = np.concatenate([w, G[:-5]]), zk, cur + 0.05
        p = opt._params(gh, zh, th_prev)
        assert float(opt.eval_(np.concatenate([e, [s_]]), p)[0]) == pytest.approx(want, rel=1e-10)
        z, theta, info = opt.step(gh, zh, th_prev)
        _, _, ref = gyro_only.step(gh, zh, th_prev)
        assert info["success"] or info["fallback_used"]
        if horizon == 1:
            w = model.predict(gh, np.concatenate([z, zh]))
            assert info["objective"] == pytest.approx(float(lam @ (w[:5] ** 2)), rel=1e-7)
        assert info["objective"] > ref["objective"]
    # F predicts [gyro, tilt]: a weight on its angular momentum (or acceleration) has nothing to weigh
    for channel in ("angmom", "acc"):
        with pytest.raises(ConfigError, match="config 'channel'.*gyro, tilt"):
            setup(make([*both, Predicted(channel, (1.0, 1.0, 1.0))]))
    with pytest.raises(ConfigError, match="config 'weights'"):
        Predicted("gyro", [1.0, 1.0])
    with pytest.raises(ConfigError, match="config 'weights'"):
        Predicted("tilt", [1.0, 1.0, 1.0])
