"""The walk_opt study: baseline, exploration, the learning loop of each optimiser, the faster gaits.

:func:`regenerate` runs it all, saves every executed run under ``out/runs/`` and returns the metrics (the
caller writes ``metrics.json``); the figures go into ``out`` when ``settings['figures']``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from pathlib import Path

from hoapexp.regen.execute import Run
from hoapexp.regen.loop import LoopSettings, baseline_run, exploration, latent_exploration, learning_loop
from hoapexp.regen.walk_metrics import ratios, walk_metrics

log = logging.getLogger("hoapexp")


def _summary_row(name: str, m: dict) -> list:
    g = m["gyro_rms"]
    return [
        name,
        g[0],
        g[1],
        g[2],
        m["distance_m"],
        m["speed_m_s"],
        m["heading_drift_deg"],
        m["lateral_drift_m"],
        "yes" if m["fell"] else "no",
        m["angmom_rms"],
        m.get("solve_ms_median"),
        m.get("solve_ms_p95"),
    ]


HEADER = [
    "run",
    "gyro x",
    "gyro y",
    "gyro z",
    "dist m",
    "speed m/s",
    "heading deg",
    "lateral m",
    "fell",
    "L rms",
    "solve ms med",
    "solve ms p95",
]


def regenerate(
    sim,
    replay,
    settings: LoopSettings,
    s: dict,
    make_model: Callable[[str], object],
    make_opt: Callable[..., Callable[[], object]],
    out: Path,
) -> dict:
    """Run the study; ``make_opt(kind, eps_scale=1.0, speedup=False)`` gives a factory of fresh optimisers of
    that kind (``speedup``: as set for the faster gaits)."""
    from tabulate import tabulate

    runs_dir = Path(out) / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)

    def save(run: Run) -> None:
        run.save(runs_dir / f"{run.name}.npz")

    step = replay.phase_rate * settings.control_dt
    delta = float(s["phase_floor"]) * step
    base = baseline_run(sim, replay, settings)
    save(base)
    mb = walk_metrics(sim, base)
    metrics: dict = {"baseline": mb, "exploration": [], "optimisers": {}, "speedups": {}}
    rows = [_summary_row("baseline", mb)]
    opt_of = {k: make_opt(k)() for k in s["optimisers"]}  # as configured, not yet set up
    eps_of = {k: float(o.eps_theta) for k, o in opt_of.items()}
    eps_explore = s.get("explore_eps_theta") or (max(eps_of.values()) if eps_of else 0.1)
    metrics["explore_eps_theta"] = float(eps_explore)

    def keep(runs: list[Run]) -> list[Run]:
        for r in runs:
            save(r)
            metrics["exploration"].append({"name": r.name, **walk_metrics(sim, r)})
        return runs

    # iteration 0's random replays, one set per hold the optimisers' F ask for (regen.explore_hold_steps:
    # explore0, ...; regen.latent_explore_hold_steps, where it differs: explore_l0, ...), the same seeds
    hold_of = {k: settings.hold_of(k) for k in s["optimisers"]}
    explore_of_hold: dict[int, list[Run]] = {}
    needed = set(hold_of.values()) or {settings.explore_hold_steps}  # no optimiser: the default set
    for h in [h for h in dict.fromkeys([settings.explore_hold_steps, *hold_of.values()]) if h in needed]:
        own = dataclasses.replace(settings, explore_hold_steps=h)
        prefix = "explore" if h == settings.explore_hold_steps else "explore_l"
        explore_of_hold[h] = keep(exploration(sim, replay, own, eps_explore, prefix=prefix, delta=delta))
    # the latent optimiser's F alone also sees postures off the curve, inside its tube
    explore_z: list[Run] = []
    if "latent3d" in s["optimisers"] and settings.latent_explore_runs > 0:
        radius = float(opt_of["latent3d"].tube_radius)
        explore_z = keep(latent_exploration(sim, replay, settings, eps_explore, radius, delta=delta))
    final_data: dict[str, list[Run]] = {}
    best: dict[str, Run] = {}
    for kind in s["optimisers"]:
        data = [base, *explore_of_hold[hold_of[kind]], *(explore_z if kind == "latent3d" else [])]
        res = learning_loop(
            sim, replay, kind, make_model, make_opt(kind), data, settings, delta=delta, on_run=save
        )
        its = []
        for r in res:
            m = walk_metrics(sim, r["run"])
            its.append(
                {
                    "iteration": len(its) + 1,
                    **m,
                    **ratios(m, mb),
                    "model_train_rms": r["train_rms"],
                    "model_held_out_rms": r["held_out_rms"],
                    "dense_check": r["check"],
                    "n_train_runs": r["n_train_runs"],
                }
            )
            rows.append(_summary_row(r["run"].name, m))
        phase = kind == "phase"
        fin = its[-1]
        # a sweeper's objective (objective=optimisers.<kind>.score): the mean gyro ratio of the final walk
        # where it keeps the replay's distance and stays up; none (a failed trial) otherwise
        kept = not fin["fell"] and fin["distance_ratio"] >= 1.0
        score = float(sum(fin["gyro_rms_ratio"]) / 3) if kept else None
        metrics["optimisers"][kind] = {"eps_theta": eps_of[kind], "iterations": its, "final": fin,
                                       "score": score, "lag_cost": settings.lag_cost_of(kind),
                                       "lag_integral_steps": settings.lag_integral_steps if phase else 0.0}
        final_data[kind] = data
        best[kind] = res[-1]["run"]
    log.info("\n%s", tabulate(rows, headers=HEADER, floatfmt=".3f"))
    metrics["table"] = {"header": HEADER, "rows": rows}

    speed_rows = []
    slc = s.get("speedup_lag_cost")
    fast = LoopSettings(
        **{**settings.__dict__, "duration_s": float(s.get("speedup_duration_s") or settings.duration_s),
           "lag_cost": settings.lag_cost if slc is None else float(slc),
           "latent_lag_cost": settings.latent_lag_cost if slc is None else float(slc)}
    )
    for k in s["speedups"] or []:
        k = float(k)
        sb = baseline_run(sim, replay, fast, speed=k, name=f"baseline_x{k:g}")
        save(sb)
        entry = {"baseline": walk_metrics(sim, sb)}
        speed_rows.append(
            [
                f"x{k:g}",
                "baseline",
                entry["baseline"]["distance_m"],
                *entry["baseline"]["gyro_rms"],
                "yes" if entry["baseline"]["fell"] else "no",
            ]
        )
        sf = s.get("speedup_floor")
        delta_k = delta * k if sf is None else float(sf) * step * k
        for kind in s["optimisers"]:
            # the interval (delta_k, delta_k + eps_k]: its upper end is the 1x one's scaled by k
            width = eps_of[kind] * k if sf is None else (eps_of[kind] + delta) * k - delta_k
            eps_k = min(width, 2 * math.pi - 1e-6)
            scale = eps_k / eps_of[kind]
            data = list(final_data[kind])
            one = dataclasses.replace(fast, exploration_runs=1, explore_hold_steps=hold_of[kind])
            # one per optimiser: their intervals (and holds) may differ
            ex = exploration(
                sim, replay, one, eps_k, prefix=f"explore_x{k:g}_{kind}_", seed_offset=1000, delta=delta_k
            )
            save(ex[0])
            data += ex
            res = learning_loop(
                sim,
                replay,
                kind,
                make_model,
                make_opt(kind, scale, speedup=True),
                data,
                fast,
                iterations=int(s.get("speedup_iterations", 1)),
                prefix=f"{kind}_x{k:g}",
                delta=delta_k,
                on_run=save,
                speed=k,
            )
            ms = [walk_metrics(sim, r["run"]) for r in res]
            m = ms[-1]
            per_it = [{key: mi[key] for key in ("distance_m", "fell", "gyro_rms")} for mi in ms]
            entry[kind] = {**m, "eps_theta": eps_k, "phase_floor_rad": delta_k, "iterations": per_it,
                           "lag_cost": fast.lag_cost_of(kind)}
            speed_rows.append(
                [f"x{k:g}", kind, m["distance_m"], *m["gyro_rms"], "yes" if m["fell"] else "no"]
            )
        metrics["speedups"][f"x{k:g}"] = entry
    if speed_rows:
        log.info(
            "faster gaits:\n%s",
            tabulate(speed_rows, headers=["speed", "run", "dist m", "gyro x", "gyro y", "gyro z", "fell"],
                     floatfmt=".3f"),
        )
    metrics["dynamics_check"] = _dynamics(metrics)
    if s.get("figures", True):
        _figures(out, sim, replay, base, best, s)
    return metrics


def _dynamics(metrics: dict) -> dict:
    ms = [metrics["baseline"], *metrics["exploration"]]
    for v in metrics["optimisers"].values():
        ms += v["iterations"]
    return {
        "angmom_max_rel_diff": float(max(m["angmom_max_rel_diff"] for m in ms)),
        "angmom_max_abs_diff": float(max(m["angmom_max_abs_diff"] for m in ms)),
        "n_runs": len(ms),
    }


def _figures(out: Path, sim, replay, base: Run, best: dict[str, Run], s: dict) -> None:
    from hoapexp.plots.regen import plot_frames, plot_gyro, plot_phase_curve

    if not best:
        return
    plot_gyro(base, best, out / "gyro_traces.png")
    for kind, run in best.items():
        plot_phase_curve(replay, run, out / f"phase_curve_{kind}.png", title=f"{kind}: visited points")
    if s.get("frames"):
        try:
            plot_frames(sim.robot.spec.name, base, best, out / "frames.png", n=int(s.get("n_frames", 4)))
        except Exception as exc:  # noqa: BLE001 - frames are optional; a GL failure must not lose the run
            log.warning("frames not rendered: %s", str(exc).splitlines()[0])
