"""task=info: load the robot in MuJoCo and Pinocchio, hold it on `home` and report its numbers."""

from __future__ import annotations

import logging
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from omegaconf import DictConfig

from hoapexp.components import instantiate_checked
from hoapexp.io import write_json
from hoapexp.robot.loader import load_robot

log = logging.getLogger("hoapexp")


def run_info(cfg: DictConfig, out: Path, hold_s: float = 2.0) -> dict:
    spec = instantiate_checked("robot", cfg.robot)
    robot = load_robot(spec)
    m = robot.mj_model
    d = mujoco.MjData(m)
    qpos0 = robot.home_qpos()
    d.qpos[:] = qpos0
    d.ctrl[:] = robot.home_ctrl()
    mujoco.mj_forward(m, d)
    z0 = float(d.xpos[robot.base_body_id][2])
    for _ in range(int(hold_s / m.opt.timestep)):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)  # positions and COM of the final state (mj_step leaves them one step behind)
    z1 = float(d.xpos[robot.base_body_id][2])
    pdata = robot.pin_model.createData()
    q_pin, _ = robot.mj_to_pin(d.qpos, d.qvel)
    com_pin = pin.centerOfMass(robot.pin_model, pdata, q_pin)
    info = {
        "robot": spec.name,
        "model_file": str(spec.model_file),
        "joints": list(spec.joints),
        "motion_joints": list(spec.motion_joints),
        "mass_mujoco_kg": float(m.body_subtreemass[0]),
        "mass_pinocchio_kg": float(pin.computeTotalMass(robot.pin_model)),
        "torso_origin_height_home_m": z0,
        "torso_origin_height_after_hold_m": z1,
        "sink_over_hold_mm": 1000 * (z0 - z1),
        "hold_s": hold_s,
        "com_difference_mujoco_pinocchio_m": float(np.abs(com_pin - d.subtree_com[robot.base_body_id]).max()),
        "mujoco_warnings": int(sum(w.number for w in d.warning)),
    }
    write_json(out / "robot_info.json", info)
    log.info("%s: %.3f kg, %s origin %.3f m after %.0f s on home (sink %.2f mm)", spec.name,
             info["mass_mujoco_kg"], spec.base_body, z1, hold_s, info["sink_over_hold_mm"])
    return info
