"""Both robots side by side: the model checks, the legs the pattern generator reads from the model, the
plan's dynamics, and an open-loop walk in MuJoCo.

    python benchmarks/bench_robots.py [--steps 8] [--out DIR]

Per robot (``hoap2``, ``g1``):

- model: mass in MuJoCo and Pinocchio, the largest difference of the angular momentum about the COM over
  100 random moving states (target: masses equal, within 1e-6);
- legs (:mod:`hoapexp.gait.body`): the joints found from each foot, which IK (closed form or Newton's
  method on the chain), the leg length and the scale of the session's lengths;
- the plan of a walk of ``--steps`` steps (:mod:`hoapexp.gait.dynamics`): its multibody ZMP against the
  reference as planned and corrected, as a fraction of the sole's half-width, and the servos' largest
  deflection under the plan's joint torques (rad, and times the leg length);
- that walk simulated open loop: the kinematic plan, the plan corrected by its whole-body dynamics, and that
  with the balance feedback (:mod:`hoapexp.gait.balance`): fell or not (when), the distance walked per 10 s of
  the walk over the leg length (the session checker's walk bound: 0.3 m per 10 s on HOAP-2's 0.2 m leg,
  1.5 leg lengths), and the simulation's speed as a multiple of real time on one core.

- the default soccer session (``data=soccer`` as it is): no fall, each behaviour within the session
  checker's bounds with its lengths scaled to the robot's leg (walks >= 1.5 leg lengths per 10 s and within
  15 degrees, turns >= 60 degrees, side-steps >= 0.75 leg lengths the right way and < 0.5 forward), the
  time to plan and simulate it on one core as a multiple of its length;
- ``python -m hoapexp robot=NAME +experiment=soccer_seg`` as it is, and with ``data.noise_std=0.003``:
  cut precision and recall, types with an action of their own, frame accuracy, wall time (each in a
  process of its own, ``--skip-segmentation`` leaves them out).

- with ``--walk-opt NAME=DIR`` (a finished ``python -m hoapexp robot=NAME +experiment=walk_opt
  hydra.run.dir=DIR``, about 10 minutes a robot): the walk study at 1x, how each run sets off
  (``regen.start``), the plain replay, the stabilised replay and each optimiser's final walk (fell, gyro
  RMS per axis over the plain replay's), the 1x targets of ``benchmarks/bench_walk_opt.py`` (yaw ratio <=
  0.71, roll and pitch lower, distance kept, no fall, angular momentum lower) and whether the optimiser is
  at or below the stabilised replay on every axis.

Written to ``--out`` (default ``outputs/bench_robots``): ``robots.json``.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

ROBOTS = ("hoap2", "g1")
#: the session checker's walk bound, leg lengths per 10 s (0.3 m on HOAP-2's 0.2 m leg)
WALK_BOUND = 1.5


def model_checks(robot) -> dict:
    m = robot.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(100):
        qpos, qvel = robot.random_state(rng)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        diff = robot.angular_momentum_mj(d) - robot.centroidal_angular_momentum_pin(qpos, qvel)
        worst = max(worst, float(np.abs(diff).max()))
    pin_mass = float(sum(robot.pin_model.inertias[i].mass for i in range(robot.pin_model.njoints)))
    return {"mass_mj": robot.total_mass(), "mass_pin": pin_mass, "angmom_max_diff": worst}


def walk(robot, steps: int, whole_body: bool, balance: bool) -> dict:
    from hoapexp.gait.balance import BalanceFeedback
    from hoapexp.gait.generator import GaitGenerator
    from hoapexp.sim.simulator import Simulator

    gen = GaitGenerator(robot, whole_body=whole_body)
    plan = gen.generate(["walk"], steps)
    sim = Simulator(robot)
    feedback = BalanceFeedback(plan, gen.com_height(), robot) if balance else None
    t0 = time.process_time()
    rec = sim.run(plan.q_cmd, plan.labels, plan.label_names, record_every=10, progress=False,
                  feedback=feedback)
    cpu = time.process_time() - t0
    b = gen.body
    moving = np.flatnonzero(np.abs(np.diff(plan.feet[:, :, 0], axis=0)).sum(axis=1) > 0)
    walk_s = (moving[-1] - moving[0]) * plan.dt if len(moving) else float("nan")
    dist = float(np.linalg.norm(rec.base_pos[-1, :2] - rec.base_pos[0, :2]))
    return {"whole_body": whole_body, "balance": balance, "fell": bool(sim.fallen),
            "fall_time": sim.fall_time, "duration": rec.n_samples * rec.dt,
            "legs_per_10s": None if sim.fallen else dist / b.leg_length * 10.0 / walk_s,
            "realtime": rec.n_samples * rec.dt / cpu}


def robot_row(name: str, steps: int, out_dir: Path, segment: bool) -> dict:
    from hoapexp.gait.body import Body
    from hoapexp.gait.generator import GaitGenerator
    from hoapexp.robot import load_robot

    robot = load_robot(name)
    body = Body(robot)
    out = {"robot": name, **model_checks(robot), "legs": [list(body.joint_names(s)) for s in (0, 1)],
           "ik": "closed form" if body.geometry is not None else "Newton on the chain",
           "leg_length": body.leg_length, "scale": body.scale, "whole_body_default": robot.spec.whole_body,
           "walks": []}
    # the plan's dynamics: its multibody ZMP as planned and corrected, the servos' deflection under it
    for passes, key in ((0, "zmp_error_planned"), (None, "zmp_error_corrected")):
        gen = GaitGenerator(robot, whole_body=True, **({} if passes is None else {"zmp_passes": passes}))
        gen.generate(["walk"], steps)
        half = float(gen.sole_half[:, 1].min())
        out[key] = gen.zmp_error_ / half
        out["servo_offset"] = gen.servo_offset_
    out["servo_offset_at_sole_mm"] = 1e3 * out["servo_offset"] * body.leg_length
    for whole, bal in ((False, False), (True, False), (True, True)):
        out["walks"].append(walk(robot, steps, whole, bal))
    out["session"] = session(name, body.scale, out_dir)
    if segment:
        out["segmentation"] = {str(n): segmentation(name, out_dir, n) for n in (0.0, 0.003)}
    return out


def session(name: str, scale: float, cache: Path) -> dict:
    """The default session of robot ``name``: planned and simulated on this core (CPU time), checked."""
    from bench_robustness import behaviours

    from hoapexp.data.soccer import SoccerSession

    src = SoccerSession(robot=name, cache_dir="", progress=False, allow_fall=True)
    t0 = time.process_time()
    rec = src.generate()
    cpu = time.process_time() - t0
    beh = behaviours(rec, scale)
    return {"fell": bool(src.fell_), "behaviours_ok": sum(b["ok"] for b in beh), "behaviours": beh,
            "seconds": rec.n_samples * rec.dt, "cpu_s": cpu, "realtime": rec.n_samples * rec.dt / cpu}


def segmentation(name: str, out: Path, noise: float) -> dict:
    """``hoapexp robot=NAME +experiment=soccer_seg`` in a process of its own (a fresh cache folder)."""
    run = out / f"seg_{name}_{noise:g}"
    cmd = [sys.executable, "-m", "hoapexp", f"robot={name}", "+experiment=soccer_seg", f"hydra.run.dir={run}",
           f"cache_dir={out / 'cache' / f'{name}_{noise:g}'}", "progress=false"]
    if noise:
        cmd.append(f"data.noise_std={noise}")
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["failed"])[-1], "wall_s": wall}
    m = json.loads((run / "metrics.json").read_text())["after_merge"]
    return {"precision": m["precision"], "recall": m["recall"], "types": m["types_captured"],
            "n_types": m["n_types"], "frame_accuracy": m["frame_accuracy"], "wall_s": wall}


def walk_study(folder: Path) -> dict:
    """The 1x figures of a finished walk study (its ``metrics.json``)."""
    from bench_walk_opt import targets_1x, under_stabilised

    m = json.loads((Path(folder) / "metrics.json").read_text())
    b, st = m["baseline"], m.get("stabilised")
    out = {"folder": str(folder), "start": m["action"].get("start") or "-",
           "baseline": {"fell": b["fell"], "gyro_rms": b["gyro_rms"]},
           "stabilised": None if not st else {"fell": st["fell"], "ratio": st["gyro_rms_ratio"]},
           "optimisers": {}}
    for kind, v in m["optimisers"].items():
        f = v["final"]
        t = targets_1x(f, b)
        under = None if not st else under_stabilised(f, st)
        out["optimisers"][kind] = {"fell": f["fell"], "ratio": f["gyro_rms_ratio"], "targets": t,
                                   "met": all(t.values()) and under is not False, "under_stabilised": under}
    return out


def _fmt_ratio(r: dict | None) -> str:
    if r is None:
        return "-"
    x, y, z = r["ratio"]
    return f"{'fell, ' if r['fell'] else ''}{x:.2f} {y:.2f} {z:.2f}"


def _fmt_seg(m: dict) -> str:
    if "error" in m:
        return "error"
    return (f"{m['precision']:.2f} / {m['recall']:.2f}, {m['types']} of {m['n_types']}, "
            f"{m['frame_accuracy']:.2f}")


def _fmt_walk(w: dict) -> str:
    if w["fell"]:
        return f"fell at {w['fall_time']:.2f} s"
    return f"{w['legs_per_10s']:.2f} legs / 10 s"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=8)
    p.add_argument("--out", default="outputs/bench_robots")
    p.add_argument("--skip-segmentation", action="store_true")
    p.add_argument("--walk-opt", action="append", default=[], metavar="NAME=DIR",
                   help="a finished walk_opt run folder of robot NAME (repeat for each robot)")
    a = p.parse_args(argv)
    studies = {}
    for item in a.walk_opt:
        name, sep, folder = item.partition("=")
        if not sep or name not in ROBOTS or not (Path(folder) / "metrics.json").is_file():
            p.error(f"--walk-opt {item}: give NAME=DIR, NAME one of {', '.join(ROBOTS)}, DIR a finished "
                    "walk_opt run folder (with metrics.json)")
        studies[name] = walk_study(Path(folder))
    logging.disable(logging.WARNING)
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    rows = [robot_row(n, a.steps, out, not a.skip_segmentation) for n in ROBOTS]
    (out / "robots.json").write_text(json.dumps(rows, indent=1))
    names = [r["robot"] for r in rows]
    table = [
        ("mass MuJoCo / Pinocchio (kg)", [f"{r['mass_mj']:.3f} / {r['mass_pin']:.3f}" for r in rows]),
        ("angular momentum, max diff (target 1e-6)", [f"{r['angmom_max_diff']:.1e}" for r in rows]),
        ("leg IK", [r["ik"] for r in rows]),
        ("leg length (m), scale of the lengths", [f"{r['leg_length']:.3f}, x{r['scale']:.2f}" for r in rows]),
    ]
    table += [
        ("plan's multibody ZMP error / sole half-width", [f"{r['zmp_error_planned']:.2f}" for r in rows]),
        ("  corrected (whole_body)", [f"{r['zmp_error_corrected']:.2f}" for r in rows]),
        ("servos' deflection under the plan, max leg joint (rad)",
         [f"{r['servo_offset']:.4f}" for r in rows]),
        ("  times the leg length (mm)", [f"{r['servo_offset_at_sole_mm']:.1f}" for r in rows]),
        ("whole_body by default", [str(r["whole_body_default"]).lower() for r in rows]),
    ]
    labels = ("kinematic plan", "whole_body", "whole_body + balance feedback")
    for i, lab in enumerate(labels):
        table.append((f"walk of {a.steps} steps, {lab} (target >= {WALK_BOUND} legs / 10 s, no fall)",
                      [_fmt_walk(r["walks"][i]) for r in rows]))
    table.append(("simulation speed, x real time (one core)",
                  [f"{r['walks'][0]['realtime']:.1f}" for r in rows]))
    table.append(("default session: fell, behaviours in bounds (of 7)",
                  [f"{'fell' if r['session']['fell'] else 'no fall'}, {r['session']['behaviours_ok']}"
                   for r in rows]))
    table.append(("default session planned + simulated, x real time (target G1 >= 5)",
                  [f"{r['session']['realtime']:.1f}" for r in rows]))
    for n, lab in (("0.0", "soccer_seg"), ("0.003", "soccer_seg, noise 0.003 rad")):
        if all("segmentation" in r for r in rows):
            table.append((f"{lab}: P / R, types, frame acc (target P = R >= 0.95 / 0.90)",
                          [_fmt_seg(r["segmentation"][n]) for r in rows]))
            table.append((f"{lab}: wall time, s (target G1 <= 90 without noise)",
                          [f"{r['segmentation'][n]['wall_s']:.0f}" for r in rows]))
    if studies:
        for r in rows:
            r["walk_study"] = studies.get(r["robot"])
        ws = [studies.get(n) for n in names]
        table.append(("walk study: how a run sets off (regen.start)", [w["start"] if w else "-" for w in ws]))
        table.append(("  plain replay: fell", [str(w["baseline"]["fell"]).lower() if w else "-" for w in ws]))
        table.append(("  stabilised replay: gyro x y z / plain", [_fmt_ratio(w["stabilised"]) if w else "-"
                                                                   for w in ws]))
        for kind in sorted({k for w in ws if w for k in w["optimisers"]}):
            got = [w["optimisers"].get(kind) if w else None for w in ws]
            table.append((f"  {kind}: gyro x y z / plain (target z <= 0.71, x, y < 1, no fall)",
                          [_fmt_ratio(g) for g in got]))
            table.append((f"  {kind}: 1x targets met, at or below the stabilised replay",
                          ["-" if g is None else f"{'yes' if g['met'] else 'no'} "
                           f"({sum(g['targets'].values())} of {len(g['targets'])}, "
                           f"{'-' if g['under_stabilised'] is None else str(g['under_stabilised']).lower()})"
                           for g in got]))
    width = max(len(k) for k, _ in table)
    print(f"{'':{width}}  " + "  ".join(f"{n:>24}" for n in names))
    for k, vals in table:
        print(f"{k:{width}}  " + "  ".join(f"{v:>24}" for v in vals))
    print(f"written: {out / 'robots.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
