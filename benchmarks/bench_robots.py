"""Both robots side by side: the model checks, the legs the pattern generator reads from the model, the
plan's dynamics, and an open-loop walk in MuJoCo.

    python benchmarks/bench_robots.py [--steps 8] [--out DIR]

Per robot (``hoap2``, ``g1``):

- model: mass in MuJoCo and Pinocchio, the largest difference of the angular momentum about the COM over
  100 random moving states (target: masses equal, within 1e-6);
- legs (:mod:`hoapexp.gait.body`): the joints found from each foot, which IK (closed form or Newton's
  method on the chain), the leg length and the scale of the session's lengths;
- the plan of a walk of ``--steps`` steps: its multibody ZMP (Pinocchio's centroidal momentum of the planned
  motion) against the reference, without and with the dynamics filter, as a fraction of the sole's
  half-width;
- that walk simulated open loop, without and with the filter, and with the balance feedback
  (:mod:`hoapexp.gait.balance`) on the filtered plan: fell or not (when), the distance walked per 10 s of
  the walk over the leg length (the session checker's walk bound: 0.3 m per 10 s on HOAP-2's 0.2 m leg,
  1.5 leg lengths), and the simulation's speed as a multiple of real time on one core.

Written to ``--out`` (default ``outputs/bench_robots``): ``robots.json``.
"""

from __future__ import annotations

import argparse
import json
import logging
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


def walk(robot, steps: int, dynamics_filter: bool, balance: bool) -> dict:
    from hoapexp.gait.balance import BalanceFeedback
    from hoapexp.gait.generator import GaitGenerator
    from hoapexp.sim.simulator import Simulator

    gen = GaitGenerator(robot, dynamics_filter=dynamics_filter)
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
    half = float(gen.sole_half[:, 1].min())
    return {"filter": dynamics_filter, "balance": balance, "fell": bool(sim.fallen),
            "fall_time": sim.fall_time,
            "duration": rec.n_samples * rec.dt, "plan_zmp_error": gen.zmp_error_,
            "plan_zmp_error_of_half_width": gen.zmp_error_ / half,
            "legs_per_10s": None if sim.fallen else dist / b.leg_length * 10.0 / walk_s,
            "realtime": rec.n_samples * rec.dt / cpu}


def robot_row(name: str, steps: int) -> dict:
    from hoapexp.gait.body import Body
    from hoapexp.robot import load_robot

    robot = load_robot(name)
    body = Body(robot)
    out = {"robot": name, **model_checks(robot), "legs": [list(body.joint_names(s)) for s in (0, 1)],
           "ik": "closed form" if body.geometry is not None else "Newton on the chain",
           "leg_length": body.leg_length, "scale": body.scale, "walks": []}
    for filt, bal in ((False, False), (True, False), (True, True)):
        out["walks"].append(walk(robot, steps, filt, bal))
    return out


def _fmt_walk(w: dict) -> str:
    if w["fell"]:
        return f"fell at {w['fall_time']:.2f} s"
    return f"{w['legs_per_10s']:.2f} legs / 10 s"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=8)
    p.add_argument("--out", default="outputs/bench_robots")
    a = p.parse_args(argv)
    logging.disable(logging.WARNING)
    rows = [robot_row(n, a.steps) for n in ROBOTS]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "robots.json").write_text(json.dumps(rows, indent=1))
    names = [r["robot"] for r in rows]
    table = [
        ("mass MuJoCo / Pinocchio (kg)", [f"{r['mass_mj']:.3f} / {r['mass_pin']:.3f}" for r in rows]),
        ("angular momentum, max diff (target 1e-6)", [f"{r['angmom_max_diff']:.1e}" for r in rows]),
        ("leg IK", [r["ik"] for r in rows]),
        ("leg length (m), scale of the lengths", [f"{r['leg_length']:.3f}, x{r['scale']:.2f}" for r in rows]),
    ]
    labels = ("open loop", "dynamics filter", "filter + balance feedback")
    for i, lab in enumerate(labels):
        table.append((f"plan ZMP error / sole half-width, {lab}",
                      [f"{r['walks'][i]['plan_zmp_error_of_half_width']:.2f}" for r in rows]))
    for i, lab in enumerate(labels):
        table.append((f"walk of {a.steps} steps, {lab} (target >= {WALK_BOUND} legs / 10 s, no fall)",
                      [_fmt_walk(r["walks"][i]) for r in rows]))
    table.append(("simulation speed, x real time (one core)",
                  [f"{r['walks'][0]['realtime']:.1f}" for r in rows]))
    width = max(len(k) for k, _ in table)
    print(f"{'':{width}}  " + "  ".join(f"{n:>24}" for n in names))
    for k, vals in table:
        print(f"{k:{width}}  " + "  ".join(f"{v:>24}" for v in vals))
    print(f"written: {out / 'robots.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
