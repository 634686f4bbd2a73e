"""Per-step solve time and answer quality of the phase and latent optimisers (figures, not timed tests).

    python benchmarks/bench_optim.py [--steps 300] [--eps 0.3] [--no-compile] [--only phase|latent|horizon]
    python benchmarks/bench_optim.py --only horizon [--horizon 10]

On a TimeDelayRBF trained on the synthetic systems of ``hoapexp.regen.model.synthetic`` it runs the same steps
(histories from a held-out run) through each solver setting and, in the same loop, a dense-grid search
(2000 phases) as the reference. Printed per setting: build time, median and 95th percentile step time,
the dense search's median time on the same steps (ratio), the largest objective gap to the dense grid
(phase: optimiser minus dense, <= 0 means at least as good; latent: the same against the on-curve dense
search, negative means the tube found better postures), fallbacks. Targets: phase median <= 1 ms, latent
median <= 5 ms. Timings are wall clock on a shared machine: compare rows of one run, not across runs.

The horizon table times the receding-horizon phase objective (``optimisers.phase.horizon``) on the synthetic
system with a hidden tilt (F with sensors [gyro, tilt]), built from F's scalar SX expression (the
reference) and from its dense MX form (``dense_rollout``, the default), on the same steps, with a 200-point
dense grid; once for each F form of ``--forms``: the plain network (order 3, 150 centres) and the RBF-ARX
form of ``+experiment=walk_opt`` (order 4, 32 units; the preset also senses the accelerometer and
uses ``--horizon 5``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tabulate import tabulate

from hoapexp.regen.model.rbf import TimeDelayRBF
from hoapexp.regen.model.synthetic import latent_curve, latent_problem, latent_runs, phase_runs
from hoapexp.regen.objective.terms import Predicted
from hoapexp.regen.optimise.latent import Latent3DOptimiser
from hoapexp.regen.optimise.phase import PhaseOptimiser

PHASE_SETTINGS = [
    ("sqpmethod qrqp L-BFGS", dict(solver="sqpmethod")),
    ("sqpmethod qrqp exact", dict(solver="sqpmethod", hessian="exact")),
    ("ipopt", dict(solver="ipopt")),
    ("grid only (17 points)", dict(solver="grid")),
    ("sqpmethod qrqp L-BFGS, compiled", dict(solver="sqpmethod", compile=True)),
]
LATENT_SETTINGS = [
    ("sqpmethod qpoases exact", dict(solver="sqpmethod")),
    ("sqpmethod qpoases L-BFGS", dict(solver="sqpmethod", hessian="limited-memory")),
    ("sqpmethod qrqp exact", dict(solver="sqpmethod", qpsol="qrqp")),
    ("ipopt", dict(solver="ipopt")),
    ("sqpmethod qpoases exact, compiled", dict(solver="sqpmethod", compile=True)),
]


def _ms(x) -> str:
    return f"{1e3 * float(x):.3f}"


def _run_settings(settings, compile: bool, n_cols: int, build, cases, step, dense, ratio_fmt: str = ".1f",
                  extra=None) -> list[list]:
    """One row per solver setting: ``build(kw)`` the optimiser, then for every case ``step(opt, case)`` ->
    info and ``dense(opt, case)`` -> the dense grid's objective, timed in the same loop. ``extra(infos,
    f_refs)`` -> (columns before the fallbacks, columns after them)."""
    rows = []
    for name, kw in settings:
        if kw.get("compile") and not compile:
            continue
        t0 = time.perf_counter()
        try:
            opt = build(kw)
        except Exception as exc:  # noqa: BLE001 - e.g. no working C compiler: report it, go on
            rows.append([name, f"setup failed: {exc}"] + [""] * (n_cols - 2))
            continue
        build_s = time.perf_counter() - t0
        t_opt, t_ref, infos, f_refs = [], [], [], []
        for case in cases:
            info = step(opt, case)
            t1 = time.perf_counter()
            f_refs.append(dense(opt, case))
            t_ref.append(time.perf_counter() - t1)
            t_opt.append(info["solve_time_s"])
            infos.append(info)
        gaps = [i["objective"] - f for i, f in zip(infos, f_refs, strict=True)]
        before, after = extra(infos, f_refs) if extra else ([], [])
        rows.append(
            [
                name,
                f"{build_s:.2f}",
                _ms(np.median(t_opt)),
                _ms(np.percentile(t_opt, 95)),
                _ms(np.median(t_ref)),
                f"{np.median(t_ref) / np.median(t_opt):{ratio_fmt}}",
                f"{max(gaps):.2e}",
                *before,
                sum(bool(i["fallback_used"]) for i in infos),
                *after,
            ]
        )
    return rows


def bench_phase(steps: int, eps: float, compile: bool) -> list[list]:
    runs = phase_runs(n_runs=5, T=max(400, steps + 3), eps_theta=0.3, seed=0)
    model = TimeDelayRBF(seed=0).fit(runs[:4])
    print(
        f"phase model: held-out one-step RMS {np.round(model.one_step_error(runs[4:]), 4)} "
        f"(gyro std {np.round(runs[4][0].std(0), 3)})"
    )
    g, th = runs[4]
    rng = np.random.default_rng(0)
    cases = [
        (np.concatenate([g[t], g[t - 1]]), np.array([th[t - 1], th[t - 1] - rng.uniform(0, 0.3)]))
        for t in range(2, 2 + steps)
    ]
    return _run_settings(
        PHASE_SETTINGS, compile, 8,
        build=lambda kw: PhaseOptimiser(eps_theta=eps, **kw).setup(model),
        cases=cases,
        step=lambda opt, c: opt.step(*c)[1],
        dense=lambda opt, c: opt.dense_search(*c)[1],
    )


def bench_latent(steps: int, eps: float, compile: bool) -> list[list]:
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=5, T=max(400, steps + 3), eps_theta=0.3, seed=0)
    model = TimeDelayRBF(input="z", seed=0).fit(runs[:4])
    dec, xm, xs, lo, hi = latent_problem(curve)
    print(f"latent model: held-out one-step RMS {np.round(model.one_step_error(runs[4:]), 4)}")
    g, z = runs[4]
    th = thetas[4]
    cases = [(np.concatenate([g[t], g[t - 1]]), z[t - 1], th[t - 1]) for t in range(2, 2 + steps)]

    def extra(infos, f_refs):
        rel = [i["objective"] / max(f, 1e-300) for i, f in zip(infos, f_refs, strict=True)]
        worst = max([0.0] + [max(i["tube_distance"] - 0.1, i["joint_violation"]) for i in infos])
        return [f"{np.mean(rel):.3f}"], [f"{worst:.1e}"]

    return _run_settings(
        LATENT_SETTINGS, compile, 10,
        build=lambda kw: Latent3DOptimiser(eps_theta=eps, tube_radius=0.1, **kw).setup(
            model, curve, dec, xm, xs, lo, hi
        ),
        cases=cases,
        step=lambda opt, c: opt.step(*c)[2],
        dense=lambda opt, c: opt.dense_search(*c)[2],
        ratio_fmt=".2f",
        extra=extra,
    )


HORIZON_SETTINGS = [
    ("scalar SX rollout (reference)", dict(dense_rollout=False)),
    ("dense MX rollout", dict()),
    ("dense MX rollout, compiled", dict(compile=True)),
]


HORIZON_MODELS = {
    # the plain time-delay network
    "rbf": dict(order=3, n_centres=150),
    "rbf_arx": dict(order=4, n_centres=32, width_scale=1.0, ridge=0.01, form="rbf_arx"),  # walk_opt
}


def bench_horizon(steps: int, horizon: int, compile: bool, form: str = "rbf") -> list[list]:
    from hoapexp.regen.model.synthetic import tilt_phase_runs

    runs = tilt_phase_runs(n_runs=5, T=max(400, steps + 5), eps_theta=0.3, seed=0)
    model = TimeDelayRBF(seed=0, sensors=["gyro", "tilt"], **HORIZON_MODELS[form]).fit(runs[:4])
    x, th = runs[4]
    o = model.order
    cases = [(np.concatenate([x[t - i] for i in range(o)]), np.array([th[t - 1 - i] for i in range(o - 1)]))
             for t in range(o, o + steps)]
    gamma = [Predicted("gyro", (1.0, 2.0, 4.0))]  # on the predicted gyro only, the tilt unweighted
    return _run_settings(
        HORIZON_SETTINGS, compile, 8,
        build=lambda kw: PhaseOptimiser(eps_theta=0.3, terms=gamma, horizon=horizon,
                                        dense_grid=200, **kw).setup(model, rollout_step=0.15),
        cases=cases,
        step=lambda opt, c: opt.step(*c)[1],
        dense=lambda opt, c: opt.dense_search(*c)[1],
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--eps", type=float, default=0.3)
    ap.add_argument("--no-compile", action="store_true", help="skip the JIT-compiled settings (gcc)")
    ap.add_argument("--only", choices=["phase", "latent", "horizon"], default=None)
    ap.add_argument("--horizon", type=int, default=10, help="horizon of the horizon table (default 10)")
    ap.add_argument("--forms", nargs="+", choices=sorted(HORIZON_MODELS), default=["rbf", "rbf_arx"],
                    help="F's forms in the horizon table (default both)")
    a = ap.parse_args()
    phase_head = ["setting", "build s", "median ms", "p95 ms", "dense-grid median ms", "dense/opt",
                  "max gap to dense", "fallbacks"]
    if a.only in (None, "phase"):
        rows = bench_phase(a.steps, a.eps, not a.no_compile)
        print(f"\nPHASE optimiser, eps_theta={a.eps}, {a.steps} steps (target: median <= 1 ms)")
        print(tabulate(rows, headers=phase_head))
    if a.only in (None, "horizon"):
        n = min(a.steps, 60)
        for form in a.forms:
            rows = bench_horizon(n, a.horizon, not a.no_compile, form)
            ref = float(rows[0][2]) if rows and rows[0][2] else float("nan")
            for r in rows:
                r.insert(3, f"{ref / float(r[2]):.1f}" if r[2] else "")
            kw = ", ".join(f"{k} {v}" for k, v in HORIZON_MODELS[form].items() if k != "form")
            print(f"\nHORIZON {a.horizon} phase objective, F form {form} ({kw}), sensors [gyro, tilt], {n} "
                  f"steps (reference: the scalar SX rollout, measured in this run)")
            print(tabulate(rows, headers=[*phase_head[:3], "speed-up vs reference", *phase_head[3:]]))
    if a.only in (None, "latent"):
        n = min(a.steps, 200)
        rows = bench_latent(n, a.eps, not a.no_compile)
        print(f"\nLATENT optimiser, eps_theta={a.eps}, tube 0.1, {n} steps (target: median <= 5 ms)")
        print(
            tabulate(
                rows,
                headers=[
                    "setting",
                    "build s",
                    "median ms",
                    "p95 ms",
                    "on-curve dense median ms",
                    "dense/opt",
                    "max gap to dense",
                    "mean obj/dense",
                    "fallbacks",
                    "worst constraint excess",
                ],
            )
        )


if __name__ == "__main__":
    main()
