"""The walk_opt study as stages: baseline, exploration, each optimiser's learning iterations, each faster
gait.

:class:`WalkStudy` holds what every stage reads (the simulator, the replay, the settings, the optimisers'
specs) and what they produced (the runs, by name); each stage is one method with its inputs as arguments
and its runs and metrics as its result, saved under ``out/runs/`` as it goes. :meth:`WalkStudy.run` runs
them in order and returns the metrics (the caller writes ``metrics.json``).

The runs that do not depend on a learned F (the plain replays, the exploration) are stages of the cache
(:mod:`hoapexp.cache`, ``walk_run``), keyed by the replay's key, the run's policy and timing and the code
that executes it: a sweep over the optimisers' settings, or a run started again after an interruption,
records them once.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hoapexp.cache import code_hash, key_of, stage
from hoapexp.regen.control.execute import Run, run_policy
from hoapexp.regen.control.explore import CycleRate
from hoapexp.regen.objective.terms import Lag
from hoapexp.regen.replay.cycle import deformed, followed
from hoapexp.regen.replay.limits import followable_speed, reacher
from hoapexp.regen.study.loop import (
    Gait,
    OptimiserSpec,
    baseline_run,
    explore_run,
    joint_step,
    latent_explore_run,
    learning_loop,
    reach_explore_run,
)
from hoapexp.regen.study.metrics import (
    ratios,
    speed_ratio,
    travel_speed,
    walk_metrics,
    walk_summary,
    walking_window,
)
from hoapexp.regen.study.plan import around, at_speed, gait, with_direction
from hoapexp.regen.study.settings import Regen
from hoapexp.seeds import child_seed

log = logging.getLogger("hoapexp")

#: the learning seed's parts (hoapexp.seeds.child_seed): the 1x exploration runs (by number), the latent F's
#: runs off the curve (by number), the exploration run of each faster gait
EXPLORE, EXPLORE_OFF_CURVE, EXPLORE_FASTER = 0, 1, 2
#: the code a plain or exploration run executes (with the robot's files, in the replay's key)
RUN_CODE = ("hoapexp.regen.control", "hoapexp.regen.replay", "hoapexp.sim", "hoapexp.robot",
            "hoapexp.models_io", "hoapexp.data.recording")

HEADER = ["run", "gyro x", "gyro y", "gyro z", "dist m", "speed m/s", "heading deg", "lateral m", "fell",
          "L rms", "solve ms med", "solve ms p95"]
SPEED_HEADER = ["speed", "run", "dist m", "m/s", "x 1x speed", "x ceiling", "gyro x", "gyro y", "gyro z",
                "heading deg", "fell"]


def _summary_row(name: str, m: dict) -> list:
    g = m["gyro_rms"]
    return [name, g[0], g[1], g[2], m["distance_m"], m["speed_m_s"], m["heading_drift_deg"],
            m["lateral_drift_m"], "yes" if m["fell"] else "no", m["angmom_rms"], m.get("solve_ms_median"),
            m.get("solve_ms_p95")]


def _lag(spec: OptimiserSpec) -> tuple[float, float]:
    """(weight, integral_steps) of the optimiser's lag term, (0, 0) without one."""
    lag = next((t for t in spec.build_terms() if isinstance(t, Lag)), None)
    return (lag.weight, lag.integral_steps) if lag is not None else (0.0, 0.0)


class WalkStudy:
    """The study of one action: ``specs`` by kind (and ``<kind>@speedup``, see
    :func:`hoapexp.regen.study.plan.optimiser_specs`), ``make_model(input)`` a fresh F."""

    def __init__(self, sim, replay, s: Regen, specs: dict[str, OptimiserSpec],
                 make_model: Callable[[str], object], out: Path, seed: int, progress: bool = False,
                 figures: bool = True, replay_key: str | None = None, cache_dir: str | None = None,
                 stabiliser=None, ceiling: Callable[[], dict] | None = None):
        if s.max_joint_speed is None:  # the robot's joint speed limit
            s = dataclasses.replace(s, max_joint_speed=float(sim.robot.spec.max_joint_speed))
        self.sim, self.replay, self.s, self.specs = sim, replay, s, specs
        self.make_model, self.seed, self.progress, self.figures = make_model, int(seed), progress, figures
        self.out = Path(out)
        self.runs_dir = self.out / "runs"
        self.one = gait(s, replay.phase_rate)
        self.kinds = list(s.optimisers)
        # the fastest replay of the same excursions the joint speed limit lets the robot follow
        self.followable = followable_speed(replay, s.max_joint_speed)
        # runs are cached only where the replay has a key (None: every run computed)
        self.replay_key, self.cache_dir = replay_key, cache_dir
        # the feedback stabiliser (None: none): a peer of the optimisers, and with
        # regen.stabilise_optimisers carried by their walks and their F's exploration
        active = stabiliser is not None and getattr(stabiliser, "active", True)
        self.stabiliser = stabiliser if active else None
        self.under = self.stabiliser if s.stabilise_optimisers else None
        # the pattern generator's fastest straight walk (hoapexp.gait.ceiling), computed when a faster gait
        # needs it
        self._ceiling_of, self.ceiling = ceiling, None

    def save(self, run: Run) -> Run:
        run.save(self.runs_dir / f"{run.name}.npz")
        return run

    def _metrics(self, run: Run) -> dict:
        return walk_metrics(self.sim, run)

    def _run(self, name: str, policy: dict, duration_s: float, compute: Callable[[], Run],
             stabiliser=None) -> Run:
        """A run that needs no learned F, from the cache (``walk_run``) where the replay has a key; saved."""
        if self.replay_key is None:
            return self.save(compute())
        s = self.s
        if stabiliser is not None:
            policy = {**policy, "stabiliser": stabiliser.describe()}
        key = key_of("walk_run", self.replay_key, name, policy, duration_s, s.control_dt, s.blend_s,
                     s.max_joint_speed, code_hash(*RUN_CODE))
        return self.save(stage("walk_run", key, compute, self.cache_dir, label=f"walk_run {name}"))

    # ------------------------------------------------------------------ stages
    def baseline(self, g: Gait, name: str = "baseline", stabiliser=None) -> tuple[Run, dict]:
        """The plain replay at gait ``g`` (with ``stabiliser``: the stabilised replay)."""
        def compute() -> Run:
            return baseline_run(self.sim, self.replay, self.s, g, name, self.progress, stabiliser)

        run = self._run(name, {"constant": g.step}, g.duration_s, compute, stabiliser)
        return run, self._metrics(run)

    def explore_eps(self) -> float:
        """Iteration 0's eps_theta: regen.explore.eps_theta, else the largest of the optimisers'."""
        eps = [self.specs[k].eps_theta for k in self.kinds]
        return float(self.s.explore.eps_theta or (max(eps) if eps else 0.1))

    def explore(self, g: Gait, eps: float, hold: int, seed: int, name: str) -> Run:
        """One exploration run at gait ``g``: random phase steps in (floor, floor + eps], held ``hold``."""
        policy = {"random": eps + g.floor, "low": g.floor, "hold": hold, "seed": seed}
        return self._run(name, policy, self.s.explore.duration_s or g.duration_s,
                         lambda: explore_run(self.sim, self.replay, self.s, g, eps, hold, seed, name,
                                             self.progress, self.under), self.under)

    def reach_explore(self, g: Gait, spec: OptimiserSpec, seed: int, name: str, replay=None) -> Run:
        """A faster gait's exploration for the latent optimiser's F: random phase steps and target offsets
        in its tube around ``replay``'s curve (default: the action's), each point sent the one the joint
        speed limit reaches (:func:`reach_explore_run`)."""
        replay = replay or self.replay
        radius = float(spec.node.tube_radius)
        policy = {"reach": spec.eps_theta + g.floor, "low": g.floor,
                  "hold": self.s.explore.hold_of("latent3d"), "seed": seed, "radius": radius,
                  "curve": None if replay.offset is None else replay.offset.describe()}
        return self._run(name, policy, self.s.explore.duration_s or g.duration_s,
                         lambda: reach_explore_run(self.sim, replay, self.s, g, spec.eps_theta, radius,
                                                   seed, name, self.progress, self.under), self.under)

    def exploration(self) -> tuple[dict[int, list[Run]], list[Run]]:
        """Iteration 0's random replays, one set per hold the optimisers' F ask for (explore0, ...; a latent
        hold of its own: explore_l0, ...), the same seeds; and the latent F's replays off the curve ->
        (runs by hold, latent runs)."""
        s, eps = self.s, self.explore_eps()
        holds = [s.explore.hold_of(k) for k in self.kinds] or [s.explore.hold_steps]
        by_hold: dict[int, list[Run]] = {}
        for h in dict.fromkeys([s.explore.hold_steps, *holds]):
            if h not in holds:
                continue
            prefix = "explore" if h == s.explore.hold_steps else "explore_l"
            by_hold[h] = [self.explore(self.one, eps, h, child_seed(self.seed, EXPLORE, i), f"{prefix}{i}")
                          for i in range(s.explore.runs)]
        off_curve: list[Run] = []
        if "latent3d" in self.kinds and s.explore.latent_runs > 0:
            radius = float(self.specs["latent3d"].node.tube_radius)
            for i in range(s.explore.latent_runs):
                name, seed = f"explore_latent{i}", child_seed(self.seed, EXPLORE_OFF_CURVE, i)
                policy = {"random": eps + self.one.floor, "low": self.one.floor, "hold": s.explore.hold_steps,
                          "seed": seed, "radius": radius}
                off_curve.append(self._run(name, policy, s.explore.duration_s or self.one.duration_s,
                                           lambda n=name, sd=seed: latent_explore_run(
                                               self.sim, self.replay, s, self.one, eps, radius, sd, n,
                                               self.progress, self.under), self.under))
        return by_hold, off_curve

    def learn(self, spec: OptimiserSpec, g: Gait, data: list[Run], iterations: int, prefix: str,
              replay=None) -> list[dict]:
        """``iterations`` learning iterations of one optimiser at gait ``g`` on ``data`` (extended), on
        ``replay``'s curve (default: the action's)."""
        return learning_loop(self.sim, replay or self.replay, spec, g, self.make_model, data, self.s,
                             iterations, prefix, on_run=self.save, progress=self.progress,
                             stabiliser=self.under)

    def faster(self, k: float, final_data: dict[str, list[Run]]) -> tuple[dict, list[list]]:
        """Gait ``k`` x: its plain (and stabilised) replay, then each optimiser's walk (:meth:`optimise_at`)
        -> (metrics entry, table rows). Each walk is judged by its speed: ``speed_ratio``, its speed over
        the 1x replay's."""
        g = gait(self.s, self.replay.phase_rate, k, self.followable)
        entry = {"baseline": self._speed(self.baseline(g, f"baseline_x{k:g}")[1])}
        if self.stabiliser is not None:
            entry["stabilised"] = self._speed(self.baseline(g, f"stabilised_x{k:g}", self.stabiliser)[1])
        for kind in self.kinds:
            entry.update(self.optimise_at(kind, k, g, final_data[kind]))
        rows = [[f"x{k:g}", name, m["distance_m"], m["speed_m_s"], m["speed_ratio"], m.get("ceiling_ratio"),
                 *m["gyro_rms"], m["heading_drift_deg"], "yes" if m["fell"] else "no"]
                for name, m in entry.items()]
        return entry, rows

    def optimise_at(self, kind: str, k: float, g: Gait, runs_1x: list[Run]) -> dict[str, dict]:
        """One optimiser at gait ``g``: an exploration run in its interval and the learning iterations on
        its 1x data plus that run -> its entries. The latent optimiser with regen.speedup.cycle first finds
        the gait's new cycle (``cycle``: that cycle's own walk) and learns around it as it learns around the
        recorded one at 1x (``latent3d_steps``); its walk (``latent3d``) is the step-by-step one where that
        stays up, keeps its heading and is no slower than the cycle's, else the cycle's (``from``)."""
        data, replay, g_k, around_cycle, out = list(runs_1x), self.replay, g, False, {}
        name = f"explore_x{k:g}_{kind}_0"
        if kind == "latent3d" and self.s.speedup.cycle.enabled:
            cycle_run, found = self.new_cycle(k, g)
            out["cycle"] = {**self._speed(self._metrics(cycle_run)), "search": found["record"]}
            # around the new cycle as around the recorded one at 1x: its pace the nominal step, the
            # interval (phase_floor, phase_floor + eps_theta / step] of it, the lag term's schedule
            replay, g_k = found["followed"], around(self.one, found["gait"].schedule, g.duration_s)
            around_cycle = True
            data.append(cycle_run)
        spec = with_direction(at_speed(self.specs[f"{kind}@speedup"], self.specs[kind].eps_theta, self.one,
                                       g_k, self.s, scaled=around_cycle), self.travel)
        seed = child_seed(self.seed, EXPLORE_FASTER)
        if kind == "latent3d":
            data.append(self.reach_explore(g_k, spec, seed, name, replay))
        else:
            data.append(self.explore(g, spec.eps_theta, self.s.explore.hold_of(kind), seed, name))
        res = self.learn(spec, g_k, data, self.s.speedup.iterations, f"{kind}_x{k:g}", replay)
        ms = [self._speed(self._metrics(r["run"])) for r in res]
        keys = ("distance_m", "speed_ratio", "fell", "gyro_rms")
        steps = {**ms[-1], "eps_theta": spec.eps_theta, "phase_floor_rad": g_k.floor,
                 "iterations": [{key: mi[key] for key in keys} for mi in ms], "lag_cost": _lag(spec)[0],
                 "schedule_speed": g_k.schedule / self.one.step}
        if "cycle" not in out:
            return {kind: steps}
        limit = self.s.speedup.cycle.max_heading_deg
        kept = (not steps["fell"] and abs(steps["heading_drift_deg"]) <= limit
                and steps["speed_ratio"] >= out["cycle"]["speed_ratio"])
        best = steps if kept else out["cycle"]
        out[f"{kind}_steps"] = steps
        out[kind] = {**{k_: v for k_, v in best.items() if k_ != "search"},
                     "from": "step-by-step on the new cycle" if kept else "the new cycle"}
        return out

    def new_cycle(self, k: float, g: Gait) -> tuple[Run, dict]:
        """Gait ``k``'s new cycle (:mod:`hoapexp.regen.optimise.cycle`, a stage of the cache: ``walk_cycle``)
        and its walk over the window (a ``walk_run``) -> (the run, {candidate, gait: its pace as the gait's
        schedule, followed: the replay of the closed curve the walk followed, record: the search's, with
        ``followed_rms``, how far the points sent lie from that curve})."""
        s, c = self.s, self.s.speedup.cycle
        reach = reacher(self.replay, joint_step(s))
        ref = self.base_metrics

        def walk(cand, name: str = "cycle_search", stop: bool = True) -> Run:
            policy = CycleRate(cand.pace * g.step, deformed(self.replay, cand.offset).z_of_theta, reach)
            return run_policy(self.sim, self.replay, policy, g.duration_s, name, s.control_dt, s.blend_s,
                              s.max_joint_speed, stabiliser=self.under, stop_on_fall=stop,
                              stop_heading_deg=3 * c.max_heading_deg if stop else None)

        def measure(cand) -> dict:
            run = walk(cand)
            m = walk_summary(run)
            return {**m, "travel_speed": travel_speed(m, ref), "turned": bool(run.extras.get("turned"))}

        def compute() -> dict:
            th = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
            pts = self.replay.z_of_theta(th)
            radius = float(np.mean(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
            seed = np.random.SeedSequence([self.seed, int(round(1000 * k))])
            return c.build().search(measure, radius, g.floor / g.step, g.duration_s, seed, self.progress)

        stab = None if self.under is None else self.under.describe()
        key = key_of("walk_cycle", self.replay_key, k, dataclasses.asdict(c), g, s.control_dt, s.blend_s,
                     s.max_joint_speed, stab, self.seed, code_hash(*RUN_CODE, "hoapexp.regen.optimise.cycle"))
        found = (compute() if self.replay_key is None else
                 stage("walk_cycle", key, compute, self.cache_dir, label=f"walk_cycle x{k:g}"))
        cand = found["candidate"]
        run = self._run(f"cycle_x{k:g}", {"cycle": cand.describe(), "step": g.step}, g.duration_s,
                        lambda: walk(cand, f"cycle_x{k:g}", False), self.under)
        # the closed curve the robot followed (the joint speed limit keeps the points sent behind the new
        # curve): the latent optimiser's curve at this gait, its tube around where the walk really went
        idx = walking_window(run)
        steady = idx[idx >= idx[0] + int(round(s.blend_s / s.control_dt))]
        path = followed(self.replay, run.extras["theta"][steady], run.extras["z"][steady])
        fit = deformed(self.replay, path)
        resid = run.extras["z"][steady] - fit.z_of_theta(run.extras["theta"][steady])
        pace = dataclasses.replace(g, schedule=cand.pace * g.step)
        record = {k_: v for k_, v in found.items() if k_ != "candidate"}
        return run, {"candidate": cand, "gait": pace, "followed": fit,
                     "record": {**record, **cand.describe(), "followed": path.describe(),
                                "followed_rms": float(np.sqrt(np.mean(np.sum(resid**2, axis=1))))}}

    def _speed(self, m: dict) -> dict:
        """``m`` with its speed over the 1x replay's, both along the 1x replay's direction of travel
        (``speed_ratio``), and over the pattern generator's fastest straight walk (``ceiling_ratio``, a
        forward walk's: for an action that travels forward)."""
        out = {**m, "speed_ratio": speed_ratio(m, self.base_metrics)}
        best = (self.ceiling or {}).get("rate_limited")
        if best and self.travel[0] > abs(self.travel[1]):
            out["ceiling_ratio"] = out["speed_ratio"] * self.base_metrics["speed_m_s"] / best["speed_m_s"]
        return out

    # ------------------------------------------------------------------ the whole study
    def optimiser_entry(self, kind: str, res: list[dict], base: dict) -> tuple[dict, list[list]]:
        """metrics.json's entry of one optimiser's learning iterations at 1x, and its table rows."""
        its, rows = [], []
        for r in res:
            m = self._metrics(r["run"])
            its.append({"iteration": len(its) + 1, **m, **ratios(m, base), "model_train_rms": r["train_rms"],
                        "model_held_out_rms": r["held_out_rms"], "dense_check": r["check"],
                        "n_train_runs": r["n_train_runs"]})
            rows.append(_summary_row(r["run"].name, m))
        fin = its[-1]
        # a sweeper's objective (objective=optimisers.<kind>.score): the mean gyro ratio of the final walk
        # where it keeps the replay's distance and stays up; none (a failed trial) otherwise
        kept = not fin["fell"] and fin["distance_ratio"] >= 1.0
        spec = self.specs[kind]
        entry = {"eps_theta": spec.eps_theta, "iterations": its, "final": fin,
                 "score": float(sum(fin["gyro_rms_ratio"]) / 3) if kept else None,
                 "lag_cost": _lag(spec)[0], "lag_integral_steps": _lag(spec)[1]}
        return entry, rows

    def peer(self, mb: dict) -> tuple[Run | None, dict | None]:
        """The stabilised replay at 1x (None without a stabiliser) and its metrics with its ratios to the
        plain replay's."""
        if self.stabiliser is None:
            return None, None
        run, m = self.baseline(self.one, "stabilised", self.stabiliser)
        return run, {**m, **ratios(m, mb)}

    def learn_1x(self, first: Run, by_hold: dict[int, list[Run]], off_curve: list[Run], mb: dict,
                 metrics: dict) -> tuple[dict, dict, list[list]]:
        """Each optimiser's learning iterations at 1x, F first fitted on ``first`` (the plain or, under the
        stabiliser, the stabilised replay) and its exploration -> (training runs, final run by optimiser,
        table rows); ``metrics["optimisers"]`` filled."""
        final_data, best, rows = {}, {}, []
        for kind in self.kinds:
            data = [first, *by_hold[self.s.explore.hold_of(kind)], *(off_curve if kind == "latent3d" else [])]
            res = self.learn(self.specs[kind], self.one, data, self.s.iterations, kind)
            metrics["optimisers"][kind], more = self.optimiser_entry(kind, res, mb)
            rows += more
            final_data[kind], best[kind] = data, res[-1]["run"]
        return final_data, best, rows

    def run(self) -> dict:
        from tabulate import tabulate

        self.runs_dir.mkdir(parents=True, exist_ok=True)
        base, mb = self.baseline(self.one)
        self.base_metrics = mb
        # the way the 1x replay travels, in its start-heading frame (forward, left): what Progress pays for
        far = np.array([mb["distance_m"], mb["lateral_drift_m"]], float)
        self.travel = (far / np.linalg.norm(far)).tolist() if np.linalg.norm(far) > 0 else [1.0, 0.0]
        metrics: dict = {"baseline": mb, "exploration": [], "optimisers": {}, "speedups": {},
                         "explore_eps_theta": self.explore_eps(), "followable_speed": self.followable}
        stab, ms = self.peer(mb)
        if ms is not None:
            metrics["stabilised"] = {**ms, "stabiliser": self.stabiliser.describe(),
                                     "under_optimisers": self.under is not None}
        by_hold, off_curve = self.exploration()
        for r in [*[r for runs in by_hold.values() for r in runs], *off_curve]:
            metrics["exploration"].append({"name": r.name, **self._metrics(r)})
        first = stab if self.under is not None else base
        final_data, best, rows = self.learn_1x(first, by_hold, off_curve, mb, metrics)
        rows = [_summary_row("baseline", mb), *([_summary_row("stabilised", ms)] if ms else []), *rows]
        log.info("\n%s", tabulate(rows, headers=HEADER, floatfmt=".3f"))
        metrics["table"] = {"header": HEADER, "rows": rows}
        speed_rows = []
        if self.s.speedup.factors and self.s.speedup.ceiling and self._ceiling_of is not None:
            self.ceiling = self._ceiling_of()
            metrics["ceiling"] = {k: v for k, v in self.ceiling.items() if k != "trials"}
        for k in self.s.speedup.factors:
            metrics["speedups"][f"x{float(k):g}"], more = self.faster(float(k), final_data)
            speed_rows += more
        if speed_rows:
            log.info("faster gaits:\n%s", tabulate(speed_rows, headers=SPEED_HEADER, floatfmt=".3f"))
        metrics["dynamics_check"] = _dynamics(metrics)
        if self.figures:
            _figures(self.out, self.sim, self.replay, base, best, self.s)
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


def _figures(out: Path, sim, replay, base: Run, best: dict[str, Run], s: Regen) -> None:
    from hoapexp.plots.regen import plot_frames, plot_gyro, plot_phase_curve

    if not best:
        return
    plot_gyro(base, best, out / "gyro_traces.png")
    for kind, run in best.items():
        plot_phase_curve(replay, run, out / f"phase_curve_{kind}.png", title=f"{kind}: visited points")
    if s.frames:
        try:
            plot_frames(sim.robot.spec.name, base, best, out / "frames.png", n=int(s.n_frames))
        except Exception as exc:  # noqa: BLE001 - frames are optional; a GL failure must not lose the run
            log.warning("frames not rendered: %s", str(exc).splitlines()[0])
