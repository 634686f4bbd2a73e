"""Print the HOAP-2 model's figures: mass, standing height, MuJoCo/Pinocchio agreement, sink, speed.

Run: python benchmarks/robot_figures.py
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from hoapexp.robot import load_robot


def main(n_states: int = 200, seed: int = 0) -> None:
    robot = load_robot("hoap2")
    m, pm = robot.mj_model, robot.pin_model
    d = mujoco.MjData(m)
    pin_mass = sum(i.mass for i in pm.inertias)
    print(f"total mass MuJoCo {robot.total_mass():.6f} kg, Pinocchio {pin_mass:.6f} kg, "
          f"diff {abs(pin_mass - robot.total_mass()):.2e}")

    rng = np.random.default_rng(seed)
    com_err = h_err = h_rel = 0.0
    for _ in range(n_states):
        d.qpos[:], d.qvel[:] = robot.random_state(rng)
        mujoco.mj_forward(m, d)
        h_mj = robot.angular_momentum_mj(d)
        dh = np.linalg.norm(robot.centroidal_angular_momentum_pin(d.qpos, d.qvel) - h_mj)
        com_err = max(com_err, np.linalg.norm(robot.com_pin(d.qpos) - d.subtree_com[robot.base_body_id]))
        h_err, h_rel = max(h_err, dh), max(h_rel, dh / np.linalg.norm(h_mj))
    print(f"{n_states} random states: max |COM diff| {com_err:.2e} m, max |L diff| {h_err:.2e} kg m^2/s "
          f"(relative {h_rel:.2e})")

    mujoco.mj_resetDataKeyframe(m, d, m.key(robot.spec.home_key).id)
    z0 = d.qpos[2]
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=5000)
    wall = time.perf_counter() - t0
    up = d.xmat[m.body("torso").id].reshape(3, 3)[:, 2]
    touch = [float(d.sensor(s).data[0]) for s in robot.spec.foot_touch_sensors]
    print(f"home held 5 s: base z {z0:.5f} -> {d.qpos[2]:.5f} m (sink {1000 * (z0 - d.qpos[2]):.3f} mm), "
          f"torso tilt {np.degrees(np.arccos(up[2])):.3f} deg, COM {np.round(d.subtree_com[1], 4)}")
    print(f"touch L/R {touch[0]:.2f} / {touch[1]:.2f} N (m g = {robot.total_mass() * 9.81:.2f} N), "
          f"gyro {np.abs(d.sensor(robot.spec.gyro_sensor).data).max():.1e} rad/s, "
          f"acc {np.round(d.sensor(robot.spec.acc_sensor).data, 3)}")
    print(f"warnings {[int(w.number) for w in d.warning]}; speed {5.0 / wall:.0f}x real time on one core")


if __name__ == "__main__":
    main()
