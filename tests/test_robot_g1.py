"""The G1 of example-robot-data: its scene built from the package's URDF, MuJoCo and Pinocchio agreeing,
standing on its home pose."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hoapexp.robot import get_robot, load_robot
from hoapexp.robot.erd import ERD_ROBOTS, joint_limits, scene_file, urdf_path


@pytest.fixture(scope="module")
def g1(tmp_path_factory, monkeypatch_module):
    monkeypatch_module.setenv("HOAPEXP_CACHE", str(tmp_path_factory.mktemp("cache")))
    return load_robot("g1")


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


def test_spec_comes_from_the_urdf(g1):
    spec = get_robot("g1")
    limits = joint_limits(urdf_path(ERD_ROBOTS["g1"]))
    assert spec.joints == tuple(limits) and len(spec.joints) == 29
    assert set(spec.motion_joints) <= set(spec.joints) and len(spec.motion_joints) == 20
    assert spec.max_joint_speed == min(v for _, v in limits.values())
    m = g1.mj_model
    for n, (effort, _) in limits.items():
        a = g1.mj_actuator_id[n]
        assert m.actuator_forcerange[a, 1] == effort
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], m.jnt_range[m.joint(n).id])


def test_masses_joints_and_angular_momentum_agree(g1):
    m, pm = g1.mj_model, g1.pin_model
    assert {m.joint(i).name for i in range(m.njnt)} == {"root", *g1.spec.joints}
    assert set(pm.names[2:]) == set(g1.spec.joints)
    assert g1.total_mass() == pytest.approx(sum(i.mass for i in pm.inertias), abs=1e-9)
    assert g1.total_mass() == pytest.approx(33.34, abs=0.01)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(100):
        d.qpos[:], d.qvel[:] = g1.random_state(rng)
        mujoco.mj_forward(m, d)
        h_mj = g1.angular_momentum_mj(d)
        h_pin = g1.centroidal_angular_momentum_pin(d.qpos, d.qvel)
        worst = max(worst, float(np.abs(h_pin - h_mj).max()))
    assert worst < 1e-6


def test_home_stands_on_both_feet(g1):
    m = g1.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    z0 = d.qpos[2]
    mujoco.mj_step(m, d, nstep=2000)  # 2 s
    up = d.xmat[g1.base_body_id].reshape(3, 3)[:, 2]
    assert np.arccos(np.clip(up[2], -1.0, 1.0)) < 0.01
    assert 0.0 <= z0 - d.qpos[2] < 0.003
    fl, fr = (float(d.sensor(s).data[0]) for s in g1.spec.foot_touch_sensors)
    assert fl + fr == pytest.approx(g1.total_mass() * 9.81, rel=0.02)
    assert fl == pytest.approx(fr, rel=0.1)
    np.testing.assert_allclose(d.sensor(g1.spec.acc_sensor).data, [0, 0, 9.81], atol=0.1)


def test_the_tracking_camera_looks_at_the_standing_robot(g1):
    # the frames of the walk study render from "track"; it follows the centre of mass with the offset set
    # for home, so the base stands in front of it, not above or below its view
    m = g1.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    cam = m.camera("track").id
    to_base = d.xpos[g1.base_body_id] - d.cam_xpos[cam]
    view = -d.cam_xmat[cam].reshape(3, 3)[:, 2]
    assert np.dot(to_base, view) / np.linalg.norm(to_base) > 0.99


def test_the_scene_is_built_once_per_key(tmp_path):
    first = scene_file("g1", tmp_path)
    stamp = first.stat().st_mtime_ns
    assert scene_file("g1", tmp_path) == first and first.stat().st_mtime_ns == stamp
    assert (first.parent / "scene.xml").is_file()


def test_the_session_walks_every_behaviour_on_the_g1(g1):
    """A short session of the six behaviours on the G1 (its plan corrected by its whole-body dynamics, the
    robot's default): no fall, the walk forward by at least half its plan, each turn the right way."""
    from hoapexp.config_check import precheck_command_line
    from hoapexp.data.soccer import SoccerSession

    precheck_command_line(["robot=g1", "+experiment=soccer_seg"])  # the pipeline takes it
    beh = ["walk", "turn_left", "turn_right", "side_step_left", "side_step_right", "kick"]
    src = SoccerSession(robot="g1", behaviours=beh, steps_per_behaviour=4, cache_dir="", progress=False)
    rec = src.load()
    assert not src.fell_ and src.config()["whole_body"] is True
    lab = np.asarray(rec.labels)
    names = rec.label_names
    walk = np.flatnonzero(lab == names.index("walk"))
    scale = 0.6405 / 0.2  # the G1's leg over the reference leg
    assert rec.base_pos[walk[-1], 0] - rec.base_pos[walk[0], 0] > 0.5 * 4 * 0.03 * scale
    w, x, y, z = rec.base_quat.T
    yaw = np.unwrap(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    for name, sign in (("turn_left", 1), ("turn_right", -1)):
        k = np.flatnonzero(lab == names.index(name))
        assert sign * (yaw[k[-1]] - yaw[k[0]]) > 0.2  # two cycles of 0.2 rad, most of it
