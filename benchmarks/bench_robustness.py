"""Robustness study: the default session and the walk's 1x plain replay under other MuJoCo versions, pushes,
mass, friction and servo gains.

    python benchmarks/bench_robustness.py [--versions 4.0.1,4.1.0,4.2.0] [--jobs 2] [--out DIR]

Three runs of each case: the pattern generator's joint targets (the session) and the walk study's 1x plain
replay (``walk_opt``'s walk action of its segmentation of the default session, decoded along its phase at
the recorded pace, for the study's walk duration), each sent as they are (open loop, the project's
default); and the session with its balance feedback (``data.balance=true``, :mod:`hoapexp.gait.balance`).
Cases, each on a fresh copy of the model:

- nominal;
- pushes at mid-stance: an impulse of 2, 4 and 6 % of the body weight times 1 s, applied to the torso
  through ``xfrc_applied`` over 0.1 s, forward and to the left of the robot's heading; in the session at
  the single support nearest the middle of the first walk, in the replay at the one nearest the middle of
  the run (read from the nominal run's foot forces);
- the total mass x0.9 and x1.1 (every body's mass and inertia scaled);
- friction x0.5 and x1.5 (every geom's: a contact takes the larger of its two geoms' coefficients, so
  scaling the floor alone would not change a contact with the feet);
- the servos' gains x0.7 and x1.3 (the position actuators' stiffness and damping).

Beside them, a push-timing sweep: a walk of 10 steps pushed (each push above) at the middle of every
single support but its first and last, open loop and balanced; one push time of the session samples one
phase of the gait, the sweep samples them all.

Each MuJoCo version runs in a process of its own: the installed one as it is, another from a folder it is
installed into once (``pip install --no-deps --target``, under ``--out``/mujoco-VERSION).

A reference beside them: the robot standing on its ``home`` pose for 6 s, each case applied (pushes at 3 s):
what the body survives on both feet, with no gait and no feedback.

Per case: fell or not (and when), for the session each behaviour against the session's bounds (walks >= 0.3
m per 10 s and within 15 degrees, turns >= 60 degrees, side-steps >= 0.15 m the right way and < 0.1 m
forward), the walk's distance and heading change against the nominal case of the same version. Written to
``--out``: ``robustness.json`` and ``robustness.csv``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
PUSHES = tuple((d, p) for d in ("forward", "left") for p in (2, 4, 6))
CASES = (("nominal", None), *((f"push {d} {p}%", ("push", d, p)) for d, p in PUSHES),
         ("mass x0.9", ("mass", 0.9)), ("mass x1.1", ("mass", 1.1)),
         ("friction x0.5", ("friction", 0.5)), ("friction x1.5", ("friction", 1.5)),
         ("gains x0.7", ("gains", 0.7)), ("gains x1.3", ("gains", 1.3)))
PUSH_S = 0.1  # the push's duration; its impulse is p % of the weight times 1 s


# ---------------------------------------------------------------------------------------------- one case
def perturbed(case, push_at: float | None):
    """A Simulator class for ``case``: its model edited in place (each case runs in a process of its own)
    and, for a push, the force applied to the torso from ``push_at`` s for PUSH_S."""
    import mujoco

    from hoapexp.regen.model.sensors import yaw_from_quat
    from hoapexp.sim.simulator import Simulator

    class Perturbed(Simulator):
        def __init__(self, robot="hoap2", sim_dt: float = 1e-3, **kw):
            super().__init__(robot, sim_dt, **kw)
            m = self.model
            kind = case[0] if case else None
            if kind == "mass":
                m.body_mass[:] *= case[1]
                m.body_inertia[:] *= case[1]
            elif kind == "friction":
                m.geom_friction[:, 0] *= case[1]
            elif kind == "gains":
                m.actuator_gainprm[:, 0] *= case[1]
                m.actuator_biasprm[:, 1:3] *= case[1]
            mujoco.mj_setConst(m, self.data)
            self._torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
            self._push = 0.0 if kind != "push" else case[2] / 100.0 * float(m.body_mass.sum()) * 9.81 / PUSH_S
            self._force = None

        def _advance(self, q_cmd):
            d = self.data
            on = push_at is not None and push_at <= d.time < push_at + PUSH_S
            if on and self._force is None:  # forward or left of the robot's heading when the push starts
                yaw = float(yaw_from_quat(d.qpos[self._root + 3 : self._root + 7])[0]) + (
                    0.0 if case[1] == "forward" else np.pi / 2)
                self._force = np.r_[self._push * np.cos(yaw), self._push * np.sin(yaw), 0.0, 0.0, 0.0, 0.0]
            d.xfrc_applied[self._torso] = self._force if on else 0.0
            super()._advance(q_cmd)

    return Perturbed


def _yaw(quat: np.ndarray) -> np.ndarray:
    from hoapexp.regen.model.sensors import yaw_from_quat

    return np.unwrap(yaw_from_quat(quat)[:, 0])


def _single_supports(force: np.ndarray, t: np.ndarray) -> list[float]:
    """The middle (s) of each single support (one foot unloaded) of a recording, in time order."""
    single = (force.min(1) < 0.05 * force.sum(1).max()) & (force.max(1) > 0)
    edges = np.flatnonzero(np.diff(single.astype(int)))
    runs = [(a + 1, b + 1) for a, b in zip(edges[:-1], edges[1:], strict=False) if single[a + 1]]
    return [float(0.5 * (t[a] + t[b - 1])) for a, b in runs]


def _mid_stance(force: np.ndarray, t: np.ndarray, around: float) -> float:
    """The middle of the single support (one foot unloaded) nearest ``around`` s."""
    mids = _single_supports(force, t)
    return float(min(mids, key=lambda m: abs(m - around))) if mids else around


def behaviours(rec, scale: float = 1.0) -> list[dict]:
    """Each behaviour's forward and lateral displacement (its start heading's frame), heading change and
    whether it is within the session's bounds (their lengths times ``scale``: a robot's leg over the 0.2 m
    reference leg, :mod:`hoapexp.gait.body`)."""
    pos, yaw, lab = rec.base_pos, _yaw(rec.base_quat), np.asarray(rec.labels)
    out = []
    cut = np.flatnonzero(np.diff(lab)) + 1
    for a, b in zip(np.r_[0, cut], np.r_[cut, len(lab)] - 1, strict=True):
        name = rec.label_names[int(lab[a])].lower()
        d = pos[b, :2] - pos[a, :2]
        c, s = np.cos(yaw[a]), np.sin(yaw[a])
        fwd, lat = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        dyaw = float(np.degrees(yaw[b] - yaw[a]))
        secs = (b - a) * rec.dt
        sign = -1 if "right" in name else 1
        if "turn" in name:
            ok = sign * dyaw >= 60
        elif "side" in name:
            ok = sign * lat >= 0.15 * scale and abs(fwd) < 0.1 * scale
        elif "walk" in name:
            ok = fwd >= 0.3 * scale * secs / 10 and abs(dyaw) <= 15
        else:
            ok = True
        out.append({"name": name, "fwd": float(fwd), "lat": float(lat), "yaw_deg": dyaw, "ok": bool(ok)})
    return out


def session_case(case, push_at: float | None, out: Path | None = None, balance: bool = False) -> dict:
    from hoapexp.data.soccer import SoccerSession

    ss = SoccerSession(progress=False, cache_dir="", allow_fall=True, balance=balance)
    t0 = time.perf_counter()
    rec = ss.generate(simulator=perturbed(case, push_at))
    wall = time.perf_counter() - t0
    beh = behaviours(rec)
    walks = [b for b in beh if b["name"].startswith("walk")]
    out = {"fell": bool(ss.fell_), "behaviours_ok": sum(b["ok"] for b in beh), "behaviours": len(beh),
           "walk_fwd_m": float(sum(b["fwd"] for b in walks)),
           "heading_deg": float(np.degrees(_yaw(rec.base_quat)[-1] - _yaw(rec.base_quat)[0])),
           "real_time_x": float(rec.n_samples * rec.dt / wall), "details": beh}
    if case is None:  # where the pushes go: the first walk's middle single support
        lab = np.asarray(rec.labels)
        first = np.flatnonzero(lab == rec.label_names.index(next(n for n in rec.label_names
                                                                  if n.startswith("walk"))))
        run = first[: np.argmax(np.diff(first) > 1) + 1] if np.any(np.diff(first) > 1) else first
        out["push_at"] = _mid_stance(rec.foot_force, rec.t, float(rec.t[run[len(run) // 2]]))
    return out


def study_replay(out: Path):
    """The walk study's own 1x replay and settings: the ``walk_opt`` preset's segmentation of the default
    session (run once per MuJoCo version into ``out``) and its walk action's replay -> (settings, replay)."""
    import mujoco
    import torch

    from hoapexp.config_check import compose
    from hoapexp.tasks.regen import action_replay, check_regen
    from hoapexp.tasks.segment import run_segment

    torch.set_num_threads(1)
    cfg = compose(["+experiment=walk_opt", "progress=false"])
    s, _ = check_regen(cfg)
    folder = out / f"segmentation-{mujoco.__version__}"
    if not (folder / "models.npz").is_file():
        folder.mkdir(parents=True, exist_ok=True)
        run_segment(cfg, folder)
    _, _, _, replay, _ = action_replay(cfg, s, folder)
    return s, replay


def replay_case(case, push_at: float | None, out: Path) -> dict:
    from hoapexp.regen.study.loop import baseline_run
    from hoapexp.regen.study.metrics import walk_summary
    from hoapexp.regen.study.plan import gait

    s, rp = study_replay(out)
    sim = perturbed(case, push_at)("hoap2")
    run = baseline_run(sim, rp, s, gait(s, rp.phase_rate))
    m = walk_summary(run)
    rec = run.recording
    out = {"fell": bool(sim.fallen), "fall_time": sim.fall_time, "walk_fwd_m": float(m["distance_m"]),
           "heading_deg": float(np.degrees(_yaw(rec.base_quat)[-1] - _yaw(rec.base_quat)[0]))}
    if case is None:
        out["push_at"] = _mid_stance(rec.foot_force, rec.t, 0.5 * float(rec.t[-1]))
    return out


STAND_S, STAND_PUSH_AT = 6.0, 3.0  # the standing reference: its length and when it is pushed


def stand_case(case, push_at: float | None, out: Path | None = None) -> dict:
    """The robot holding its ``home`` pose for STAND_S, pushed at STAND_PUSH_AT: what the body survives with
    both feet down and no gait (fell or not, its largest tilt)."""
    sim = perturbed(case, push_at)("hoap2")
    home = sim.robot.joint_vector(sim.robot.home_qpos())
    n = int(round(STAND_S / sim.sim_dt))
    rec = sim.run(np.tile(home, (n, 1)), np.zeros(n, int), ["stand"], record_every=10, progress=False)
    from hoapexp.regen.model.sensors import tilt_from_quat

    roll, pitch = tilt_from_quat(rec.base_quat).T  # the up axis from vertical: cos = cos roll cos pitch
    tilt = np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0))
    return {"fell": bool(sim.fallen), "fall_time": sim.fall_time, "walk_fwd_m": 0.0,
            "heading_deg": float(np.degrees(_yaw(rec.base_quat)[-1] - _yaw(rec.base_quat)[0])),
            "max_tilt_deg": float(np.degrees(tilt).max())}


#: the push-timing sweep: a walk of 10 steps pushed at the middle of each single support but its first and
#: last, open loop and balanced (one push time of the session is one sample of the gait's phase)
SWEEP_WALK = {"behaviours": ["walk"], "steps_per_behaviour": 10}


def sweep_case(case, push_at: float | None, out: Path | None = None, balance: bool = False) -> dict:
    """The sweep's walk under ``case`` pushed at ``push_at`` (nominal: its push times)."""
    from hoapexp.data.soccer import SoccerSession

    ss = SoccerSession(progress=False, cache_dir="", allow_fall=True, balance=balance, **SWEEP_WALK)
    rec = ss.generate(simulator=perturbed(case, push_at))
    travel = float(np.linalg.norm(rec.base_pos[-1, :2] - rec.base_pos[0, :2]))
    yaw = _yaw(rec.base_quat)
    r = {"fell": bool(ss.fell_), "walk_fwd_m": travel, "heading_deg": float(np.degrees(yaw[-1] - yaw[0])),
         "push_at": push_at}
    if case is None:
        r["push_times"] = _single_supports(rec.foot_force, rec.t)[1:-1]
    return r


#: each run of a case: the open-loop session, the balanced one (pushed where the open-loop session is), the
#: replay, the standing reference and the push-timing sweep's walk open loop and balanced
RUNS = {"session": session_case, "balanced": partial(session_case, balance=True), "replay": replay_case,
        "stand": stand_case, "sweep": sweep_case, "sweep balanced": partial(sweep_case, balance=True)}
WALKS = ("session", "balanced", "replay")  # the runs that walk (the stand is the reference beside them)
SWEEPS = ("sweep", "sweep balanced")


def _one(args) -> dict:
    what, name, case, push_at, out = args
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import warnings

    import mujoco

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = RUNS[what](case, push_at, out)
    return {"run": what, "case": name, "mujoco": mujoco.__version__, "seconds": time.perf_counter() - t0, **r}


def worker(jobs: int, out: Path) -> list[dict]:
    """Every case of this process's MuJoCo: the nominal runs first (they place the pushes)."""
    with ProcessPoolExecutor(max_workers=jobs, max_tasks_per_child=1) as pool:
        nominal = list(pool.map(_one, [(w, "nominal", None, None, out) for w in (*WALKS, "sweep")]))
        at = {r["run"]: r.get("push_at") for r in nominal}
        at["balanced"] = at["session"]
        rest = [(w, n, c, at[w] if c[0] == "push" else None, out) for w in WALKS for n, c in CASES[1:]]
        stand = [("stand", n, c, STAND_PUSH_AT if c and c[0] == "push" else None, out) for n, c in CASES]
        times = next(r["push_times"] for r in nominal if r["run"] == "sweep")
        sweep = [(w, n, c, t, out) for n, c in CASES if c and c[0] == "push" for t in times for w in SWEEPS]
        return [r for r in nominal if r["run"] != "sweep"] + list(pool.map(_one, rest + stand + sweep))


# ---------------------------------------------------------------------------------------------- versions
def _site(version: str, out: Path) -> Path | None:
    """A folder holding MuJoCo ``version`` (None: the installed one is that version)."""
    import mujoco

    if mujoco.__version__ == version:
        return None
    site = out / f"mujoco-{version}"
    if not (site / "mujoco").is_dir():
        pkgs = [f"mujoco=={version}", f"mujoco-core=={version}", f"mujoco-studio=={version}"]
        r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site),
                            *pkgs], capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"error: could not install MuJoCo {version} into {site}: "
                             f"{(r.stderr.strip().splitlines() or ['pip failed'])[-1]}")
    return site


def run_version(version: str, out: Path, jobs: int) -> list[dict]:
    site = _site(version, out)
    env = dict(os.environ)
    if site is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    path = out / f"cases-{version}.json"
    r = subprocess.run([sys.executable, __file__, "--worker", str(path), "--jobs", str(jobs)], env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"error: the cases under MuJoCo {version} failed: "
                         f"{(r.stderr.strip().splitlines() or ['no output'])[-1]}")
    return json.loads(path.read_text())


def sweep_table(rows: list[dict]) -> str:
    """The push-timing sweep: per MuJoCo and push, the falls over the push times, open loop and balanced."""
    from tabulate import tabulate

    keys = sorted({(r["mujoco"], r["case"]) for r in rows if r["run"] in SWEEPS}, key=lambda k: (k[0], k[1]))
    lines = []
    for v, case in keys:
        cell = []
        for w in SWEEPS:
            mine = sorted((r for r in rows if r["run"] == w and (r["mujoco"], r["case"]) == (v, case)),
                          key=lambda r: r["push_at"])
            cell.append(f"{sum(r['fell'] for r in mine)} of {len(mine)}  "
                        + "".join("F" if r["fell"] else "." for r in mine))
        lines.append([v, case, *cell])
    return tabulate(lines, headers=["mujoco", "case (a 10-step walk)", "falls, open loop", "falls, balanced"])


def stand_table(rows: list[dict]) -> str:
    """The standing reference's cases: fell or not, the largest tilt."""
    from tabulate import tabulate

    return tabulate([[r["mujoco"], r["case"], "FELL" if r["fell"] else "-", r["max_tilt_deg"]]
                     for r in rows if r["run"] == "stand"], floatfmt=".1f",
                    headers=["mujoco", "case (standing on home)", "fell", "max tilt deg"])


def table(rows: list[dict]) -> str:
    from tabulate import tabulate

    rows = [r for r in rows if r["run"] in WALKS]
    nom = {(r["run"], r["mujoco"]): r for r in rows if r["case"] == "nominal"}
    ref = {w: nom.get((w, "4.0.1")) for w in WALKS}
    lines = []
    for r in rows:
        n = nom[(r["run"], r["mujoco"])]
        base = ref[r["run"]] if r["case"] == "nominal" else n
        base = base or n
        dist = r["walk_fwd_m"] / base["walk_fwd_m"] if base["walk_fwd_m"] else float("nan")
        lines.append([r["run"], r["mujoco"], r["case"], "FELL" if r["fell"] else "-",
                      f"{r['behaviours_ok']}/{r['behaviours']}" if "behaviours" in r else "",
                      r["walk_fwd_m"], dist, r["heading_deg"] - base["heading_deg"], r["seconds"]])
    return tabulate(lines, floatfmt=".2f", headers=[
        "run", "mujoco", "case", "fell", "behaviours in bounds", "walk m", "distance / nominal",
        "heading - nominal deg", "s"])


def targets(rows: list[dict]) -> list[tuple[str, bool]]:
    """The study's targets, each with PASS or MISS."""
    nom = {(r["run"], r["mujoco"]): r for r in rows if r["case"] == "nominal"}
    ref = {w: nom.get((w, "4.0.1")) for w in WALKS}
    out = []
    for r in rows:
        r["ok"] = not r["fell"] and r.get("behaviours_ok", 0) == r.get("behaviours", 0)
    for w in WALKS:
        mine = [r for r in rows if r["run"] == w]
        rest = [r for r in mine if not r["case"].endswith("6%")]
        bad = [f"{r['case']} ({r['mujoco']})" for r in rest if not r["ok"]]
        out.append((f"{w}: every case but the 6 % pushes walks without a fall"
                    + (", each behaviour within its bounds" if w != "replay" else "")
                    + f": {len(rest) - len(bad)} of {len(rest)}" + (f" (not: {', '.join(bad[:6])}"
                                                                   + (", ..." if len(bad) > 6 else "") + ")"
                                                                   if bad else ""), not bad))
        for r in mine:
            if r["case"].startswith("mass") or (r["case"] == "nominal" and r["mujoco"] != "4.0.1"):
                base = ref[w] if r["case"] == "nominal" else nom[(w, r["mujoco"])]
                if base is None:
                    continue
                dist = r["walk_fwd_m"] / base["walk_fwd_m"] if base["walk_fwd_m"] else float("nan")
                dh = r["heading_deg"] - base["heading_deg"]
                out.append((f"{w}, {r['case']} on MuJoCo {r['mujoco']}: distance {dist:.2f} of the nominal "
                            f"(within 10 %), heading {dh:+.1f} deg (within 10)", abs(dist - 1) <= 0.1
                            and abs(dh) <= 10 and not r["fell"]))
    for v in sorted({r["mujoco"] for r in rows}):
        for runs in (("session", "replay"), ("balanced", "replay")):
            six = [r for r in rows if r["mujoco"] == v and r["case"].endswith("6%") and r["run"] in runs]
            bad = sum(not r["ok"] for r in six)
            out.append((f"MuJoCo {v}: the 6 % pushes ({runs[0]} and replay, forward and left) fail at most "
                        f"one of {len(six)} ({bad} fail)", bad <= 1))
    for w in ("session", "balanced"):
        rt = [r["real_time_x"] for r in rows if r["run"] == w and r["case"] == "nominal"]
        if rt:
            out.append((f"{w}: simulated at {min(rt):.1f}x real time or faster on one core (>= 10x)",
                        min(rt) >= 10))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--versions", default=None, help="MuJoCo versions, comma-separated (default: installed)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(REPO / "outputs" / "bench_robustness"))
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        path = Path(args.worker)
        path.write_text(json.dumps(worker(args.jobs, path.parent), default=float))
        return 0
    import mujoco

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    versions = args.versions.split(",") if args.versions else [mujoco.__version__]
    rows = []
    for v in versions:
        print(f"MuJoCo {v}: {len(CASES)} cases of the session (open loop and balanced) and of the replay ...",
              flush=True)
        rows += run_version(v.strip(), out, args.jobs)
    print(table(rows))
    print("  distance / nominal, heading - nominal: against the same version's nominal run (a version's "
          "nominal against 4.0.1's); walk m: the session's walks' forward travel, the replay's distance")
    print(sweep_table(rows))
    print("  each push at the middle of every single support of the walk but its first and last, in time "
          "order (F: a fall)")
    print(stand_table(rows))
    print(f"  the reference: the robot holding its home pose, pushed at {STAND_PUSH_AT:g} s (what the body "
          "survives on both feet without a gait or feedback)")
    checks = targets(rows)
    print("\n== targets")
    for text, ok in checks:
        print(f"  {'PASS' if ok else 'MISS'}  {text}")
    (out / "robustness.json").write_text(json.dumps({"cases": rows, "targets": checks}, indent=1,
                                                    default=float))
    keys = ("run", "mujoco", "case", "fell", "walk_fwd_m", "heading_deg", "seconds")
    (out / "robustness.csv").write_text("\n".join([",".join(keys)] + [",".join(str(r.get(k)) for k in keys)
                                                                      for r in rows]) + "\n")
    print(f"written: {out}/robustness.json, robustness.csv")
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
