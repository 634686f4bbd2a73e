"""How far can the phase alone lower the gyro on the default walk, with a perfect predictor?

    python benchmarks/bench_lookahead.py --run DIR        # DIR from python -m hoapexp +experiment=walk_opt
    python benchmarks/bench_lookahead.py --run DIR --duration 20 --speedups 3
    python benchmarks/bench_lookahead.py --run DIR --duration 20 --horizons --speedups 1.2 1.5 2 3
                                                          # the plain replay only: which speeds walk

The learned controllers of walk_opt predict the gyro with the RBF model F. Here F is replaced by the
simulator itself (:class:`hoapexp.regen.control.lookahead.SimulatorLookahead`: every candidate phase step is
simulated ahead on a copy of the MuJoCo state), which separates the two things that limit the learned
result: the objective and the interval (which this measures) and F's fidelity (which it removes). Rows:

- the plain replay (the baseline) at each speed;
- horizon 1: the papers' one-step objective, Gamma of the next reading only, with an exact prediction;
- horizon H: the sum of Gamma over the next H control steps (the later steps at the nominal rate); with
  ``--lambda-steps NX NY NZ`` each weight counts on the first so many of them only (e.g. 10 10 5: the yaw
  rate over the first 5), as the ``steps`` of the optimisers' gyro term (``regen.cost.phase.gyro.steps``,
  :class:`hoapexp.regen.objective.Predicted`);
- with ``--tube r``: the same with the latent point also moved off the curve (the latent3d optimiser's
  freedom), a coarse search over 7 offsets per phase candidate.

Each row is measured in this run, on the same replay, and printed as ratios to the baseline at the same
speed. Runtime: about 4 s of computing per second walked for 5 candidates x 10 steps, one core.

``--model-check`` then asks how much of that F knows (``--check-only``: that alone, without the rows): F
is fitted as walk_opt fits it (``--model KEY=VALUE ...`` changes its config, e.g. ``--model
sensors=[gyro]`` for a gyro-only F on a walk_opt folder), on
the run folder's 1x recordings (``runs/baseline.npz``, ``explore*.npz``, ``phase_iter*.npz``), and at every
10th step of a plain replay the same candidates are scored twice, by the exact lookahead and by the phase
optimiser's own objective with F rolled out over the same horizon. Printed: the mean rank correlation of the
two scores (1: F orders the candidates as physics does, 0: no relation), the regret of F's pick (0: the exact
best, 1: the exact worst; random picks average about 0.5) and how often the two picks agree. And F's open-loop
rollout error on the last of those recordings (held out from this fit): F run h steps ahead on the recorded
phases, its predictions fed back, against the recorded gyro, beside two references: the gyro's own RMS
(predicting zero) and a phase-locked mean (the gyro averaged per phase bin of the other recordings, which
ignores the gyro history altogether).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def load_replay(run: Path):
    """The walk_opt replay of a run folder (its config and its segmentation), built as the task builds it."""
    from omegaconf import OmegaConf

    from hoapexp.regen.study.settings import settings
    from hoapexp.tasks.regen import action_replay

    cfg_file = run / ".hydra" / "config.yaml"
    if not cfg_file.is_file():
        sys.exit(f"error: {cfg_file} not found: pass --run a folder written by +experiment=walk_opt")
    cfg = OmegaConf.load(cfg_file)
    s = settings(cfg)
    folder = Path(s.segmentation_run) if s.segmentation_run else run / "segmentation"
    _, _, sim, replay, _ = action_replay(cfg, s, folder)
    return sim, replay, s, cfg


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=Path, required=True, help="a walk_opt run folder")
    ap.add_argument("--duration", type=float, default=10.0, help="seconds walked per row (default 10)")
    ap.add_argument("--horizons", type=int, nargs="*", default=[1, 10],
                    help="lookahead horizons (none: only the plain replay at each speed, which speeds walk)")
    ap.add_argument("--candidates", type=int, default=5)
    ap.add_argument("--lo", type=float, default=0.8, help="smallest candidate step / nominal step")
    ap.add_argument("--hi", type=float, default=1.2, help="largest candidate step / nominal step")
    ap.add_argument("--lambdas", type=float, nargs=3, default=[1.0, 1.0, 1.0])
    ap.add_argument("--lambda-steps", type=int, nargs=3, default=None, metavar=("NX", "NY", "NZ"),
                    help="per weight, the first so many steps of the horizon it counts on (the gyro term's "
                         "steps, regen.cost.phase.gyro.steps; default: all), e.g. 10 10 5 with --horizons 10")
    ap.add_argument("--speedups", type=float, nargs="*", default=[3.0])
    ap.add_argument("--tube", type=float, default=0.0,
                    help="also move the latent point off the curve, up to this radius (0: phase only)")
    ap.add_argument("--lag-cost", type=float, default=0.0,
                    help="the weight of the phase optimiser's lag term (regen.cost.phase.lag.weight) on the "
                         "lookahead rows (default 0)")
    ap.add_argument("--lag-steps", type=float, default=10.0,
                    help="its steps (regen.cost.phase.lag.steps, default 10)")
    ap.add_argument("--model-check", action="store_true", help="compare F's ranking of the candidates")
    ap.add_argument("--check-only", action="store_true",
                    help="the model check alone (at each of --horizons), without the lookahead rows")
    ap.add_argument("--model", nargs="*", default=[], metavar="KEY=VALUE",
                    help="model check: change the folder's sensorimotor config, e.g. sensors=[gyro] order=3")
    a = ap.parse_args(argv)
    from omegaconf import OmegaConf

    from hoapexp.errors import ConfigError
    from hoapexp.regen.objective.terms import check_steps

    for h in a.horizons:  # before any work, with the objective's own check
        try:
            check_steps(a.lambda_steps, 3, h, key="lambda_steps")
        except ConfigError as exc:
            ap.error(f"--lambda-steps with --horizons {h}: {exc}")

    from hoapexp.app import limited_threads

    # the task's thread count (config.yaml: threads): the replay's networks are refitted here, and torch
    # with another thread count sums in another order, giving a replay a little off the run's own
    cfg_file = a.run / ".hydra" / "config.yaml"
    threads = int(OmegaConf.load(cfg_file).get("threads", 1)) if cfg_file.is_file() else 1
    with limited_threads(threads):
        return _run(a)


def _run(a) -> int:
    import numpy as np
    from tabulate import tabulate

    from hoapexp.regen.control.execute import run_policy
    from hoapexp.regen.control.explore import ConstantRate
    from hoapexp.regen.control.lookahead import SimulatorLookahead
    from hoapexp.regen.study.metrics import walk_metrics

    sim, replay, s, _ = load_replay(a.run)
    if a.check_only:
        for H in a.horizons:
            print(model_check(a.run, sim, replay, s, H, a))
        return 0
    dt = float(s.control_dt)
    rows = []
    for speed in dict.fromkeys([1.0, *a.speedups]):  # 1x first, once
        step = replay.phase_rate * dt * speed
        kw = dict(control_dt=dt, blend_s=float(s.blend_s))
        base = walk_metrics(sim, run_policy(sim, replay, ConstantRate(step), a.duration, "baseline", **kw))
        gb = np.array(base["gyro_rms"])

        def row(name, m, secs, chosen=None, speed=speed, gb=gb, base=base):
            g = np.array(m["gyro_rms"])
            dist = m["distance_m"]
            rows.append([f"x{speed:g}", name, *g, *(g / gb), dist, dist / base["distance_m"],
                         "yes" if m["fell"] else "no", m["angmom_rms"] / base["angmom_rms"],
                         "" if chosen is None else f"{np.mean(chosen):.3f}", secs])

        row("baseline", base, 0.0)
        for H in a.horizons:
            pol = SimulatorLookahead(sim, replay, step, a.lo, a.hi, a.candidates, H, a.lambdas, dt,
                                     tube_radius=a.tube, lag_cost=a.lag_cost, lag_steps=a.lag_steps,
                                     lambda_steps=a.lambda_steps)
            t0 = time.perf_counter()
            m = walk_metrics(sim, run_policy(sim, replay, pol, a.duration, f"lookahead_h{H}", **kw))
            name = f"lookahead H={H}" + (f" tube {a.tube:g}" if a.tube > 0 else "")
            row(name, m, time.perf_counter() - t0, pol.chosen_)
            print(f"done: x{speed:g} H={H} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    print(f"run {a.run}; {a.duration:g} s walked per row; candidates {a.candidates} in [{a.lo}, {a.hi}] x "
          f"the nominal step; lambdas {a.lambdas}"
          + (f" over the first {a.lambda_steps} steps" if a.lambda_steps else "")
          + f"; lag cost {a.lag_cost:g} per {a.lag_steps:g} steps")
    head = ["speed", "controller", "gyro x", "gyro y", "gyro z", "ratio x", "ratio y", "ratio z", "dist m",
            "dist ratio", "fell", "L ratio", "mean step", "compute s"]
    # the targets' ratios to 4 decimals: a yaw ratio of 0.710 or a distance ratio of 1.000 is either side
    fmt = [".4f" if h in ("ratio x", "ratio y", "ratio z", "dist ratio", "L ratio") else ".3f" for h in head]
    print(tabulate(rows, headers=head, floatfmt=fmt))
    if a.model_check:
        for H in a.horizons:
            print(model_check(a.run, sim, replay, s, H, a))
    return 0


def rollout_check(F, pairs: list, H: int) -> str:
    """F fitted on all but the last pair, rolled out on the last: RMS error (3,) at h = 1, H/2, H."""
    import numpy as np

    train, (g, th) = pairs[:-1], pairs[-1]  # g: the sensory state (T, ns), gyro first
    F.fit(train)
    hs = sorted({1, max(1, H // 2), H})
    starts = np.arange(F.order - 1, len(g) - H - 1, 5)
    pred = F.rollout(g, th, starts, H)
    err = {h: np.sqrt(np.mean((pred[h - 1][:, :3] - g[starts + h, :3]) ** 2, axis=0)) for h in hs}
    # the phase-locked mean of the training recordings, 64 bins
    bins = 64
    tr_g = np.concatenate([p[0][:, :3] for p in train])
    g = g[:, :3]
    tr_b = (np.mod(np.concatenate([p[1] for p in train]), 2 * np.pi) / (2 * np.pi) * bins).astype(int) % bins
    mean = np.array([tr_g[tr_b == b].mean(axis=0) if np.any(tr_b == b) else np.zeros(3) for b in range(bins)])
    hb = (np.mod(th, 2 * np.pi) / (2 * np.pi) * bins).astype(int) % bins
    locked = np.sqrt(np.mean((g - mean[hb]) ** 2, axis=0))
    zero = np.sqrt(np.mean(g**2, axis=0))
    parts = "; ".join(f"h={h} {np.round(err[h], 3).tolist()}" for h in hs)
    return (f"F rollout on a held-out recording (x, y, z RMS): {parts}; predicting zero "
            f"{np.round(zero, 3).tolist()}; phase-locked mean {np.round(locked, 3).tolist()}")


def model_check(run_dir: Path, sim, replay, s, H: int, a) -> str:
    """F's ranking of the lookahead's candidates against the exact one, on a plain replay."""
    import inspect

    import numpy as np
    from hydra.utils import get_class
    from omegaconf import OmegaConf
    from scipy.stats import spearmanr

    from hoapexp.config_check import instantiate_checked
    from hoapexp.regen.control.execute import Policy, Run, run_policy
    from hoapexp.regen.control.lookahead import SimulatorLookahead
    from hoapexp.regen.objective.terms import Predicted
    from hoapexp.regen.optimise.phase import PhaseOptimiser
    from hoapexp.regen.study.loop import training_pairs

    cfg = OmegaConf.load(run_dir / ".hydra" / "config.yaml")
    # the keys of the folder's F, and the parameters of its class (a folder made before an option existed)
    known = set(cfg.sensorimotor) | set(inspect.signature(get_class(cfg.sensorimotor._target_)).parameters)
    for kv in a.model:
        key, sep, value = kv.partition("=")
        if not sep or key not in known or key == "_target_":
            keys = ", ".join(sorted(known))
            sys.exit(f"error: --model {kv!r}: expected KEY=VALUE with KEY one of {keys}")
        cfg.sensorimotor[key] = OmegaConf.create(f"v: {value}").v  # YAML: 3, 1e-6, [gyro, tilt]
    files = sorted(run_dir.glob("runs/*.npz"))
    # what the phase optimiser's F is fitted on at 1x: not the latent optimiser's own explorations
    # (explore_l*, explore_latent*) nor its runs
    names = [f for f in files if "_x" not in f.stem and not f.stem.startswith(("latent3d", "explore_l"))]
    if not names:
        return f"model check: no 1x recordings under {run_dir / 'runs'}"
    data = [Run.load(f) for f in names]
    F = instantiate_checked("sensorimotor", cfg.sensorimotor, input="theta")
    sensors = F.sensors
    lines = [rollout_check(F, training_pairs(data, "theta", sensors), H)] if len(data) > 1 else []
    F.fit(training_pairs(data, "theta", sensors))
    dt = float(s.control_dt)
    step = replay.phase_rate * dt
    look = SimulatorLookahead(sim, replay, step, a.lo, a.hi, a.candidates, H, a.lambdas, dt,
                              lambda_steps=a.lambda_steps)
    opt = PhaseOptimiser(eps_theta=1.0, horizon=H, solver="grid",
                         terms=[Predicted("gyro", tuple(a.lambdas), steps=a.lambda_steps)])
    opt.setup(F, rollout_step=step)
    out = []
    skip = min(50, int(a.duration / dt) // 2)  # the first half second is the start from the blend

    class Probe(Policy):
        order = F.order
        sensors = F.sensors

        def reset(self, theta0):
            self.hist = [float(theta0)] * max(1, F.order - 1)
            look.reset(theta0)

        def command(self, state_hist, k):
            if k >= skip and k % 10 == 0:
                look.theta, look.prev = self.hist[0], replay.targets_from_theta([self.hist[0]])[0]
                thetas = look.theta + look.candidates[:, None] + step * np.arange(H)[None, :]
                tg = replay.targets_from_theta(thetas.ravel()).reshape(len(look.candidates), H, -1)
                exact = np.array([look._score(t)[0] for t in tg])
                pred = opt.objective(np.asarray(state_hist).ravel(), np.array(self.hist), thetas[:, 0])
                rho = spearmanr(exact, pred)[0]
                regret = (exact[np.argmin(pred)] - exact.min()) / max(exact.max() - exact.min(), 1e-12)
                out.append((rho, regret, np.argmin(pred) == np.argmin(exact)))
            theta = self.hist[0] + step
            self.hist = [theta] + self.hist[:-1]
            return theta, None, {}

    run_policy(sim, replay, Probe(), a.duration, "model_check", control_dt=dt, blend_s=float(s.blend_s))
    if not out:
        lines.append(f"model check, H={H}: no probe steps in {a.duration:g} s (walk longer)")
        return "\n".join(lines)
    r = np.array(out, float)
    used = ", ".join(f.stem for f in names)
    lines.append(
        f"model check, H={H}: F ({F.form}, {F.n_centres} centres, order {F.order}, sensors "
        f"{list(F.sensors)}) fitted on {len(data)} "
        f"recordings ({used}); {len(r)} probe steps: rank correlation with the exact scores mean "
        f"{np.nanmean(r[:, 0]):.2f}, median {np.nanmedian(r[:, 0]):.2f}; regret of F's pick mean "
        f"{r[:, 1].mean():.2f} (0 best, 1 worst); same pick {100 * r[:, 2].mean():.0f}%"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
