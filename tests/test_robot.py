"""HOAP-2 model: contract names/ranges/lengths, MuJoCo-Pinocchio agreement, standing and stepping."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hoapexp.errors import ConfigError, DataError
from hoapexp.robot import ROBOTS, get_robot, load_robot

# Left-side ranges from shared/specs/hoap2.md; the right side mirrors roll and yaw: [-hi, -lo].
LEFT_RANGES = {
    "leg_joint_1": (-0.541, 1.588), "leg_joint_3": (-1.431, 1.239), "leg_joint_2": (-0.367, 0.541),
    "leg_joint_4": (-0.017, 2.269), "leg_joint_5": (-1.065, 1.065), "leg_joint_6": (-0.436, 0.436),
    "arm_joint_1": (-1.588, 2.635), "arm_joint_2": (-0.0175, 1.676), "arm_joint_3": (-1.588, 1.588),
    "arm_joint_4": (-2.007, 0.017), "arm_joint_5": (-1.047, 1.047),
}
MIRRORED = {"leg_joint_1", "leg_joint_2", "leg_joint_6", "arm_joint_2", "arm_joint_3", "arm_joint_5"}
OTHER_RANGES = {"body_joint_1": (-0.017, 1.571), "head_joint_1": (-1.047, 1.047),
                "head_joint_2": (-0.262, 1.047)}


def spec_range(name: str) -> tuple[float, float]:
    if name in OTHER_RANGES:
        return OTHER_RANGES[name]
    lo, hi = LEFT_RANGES[name[1:]]
    if name[0] == "r" and name[1:] in MIRRORED:
        return -hi, -lo
    return lo, hi


@pytest.fixture(scope="module")
def robot():
    return load_robot("hoap2")


def random_state(robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random (nq,) qpos with joints inside their ranges and a random base pose, and a (nv,) qvel."""
    m = robot.mj_model
    qpos = robot.home_qpos()
    lo, hi = np.array([spec_range(n) for n in robot.spec.joints]).T
    robot.set_joints(qpos, rng.uniform(lo, hi))
    qpos[0:3] = rng.normal(0.0, 0.3, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    return qpos, rng.normal(0.0, 2.0, m.nv)


def warnings_of(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def test_registry_and_unknown_name():
    spec = get_robot("hoap2")
    assert ROBOTS["hoap2"] is spec
    assert len(spec.joints) == 25 and len(set(spec.joints)) == 25
    assert len(spec.motion_joints) == 20 and set(spec.motion_joints) <= set(spec.joints)
    assert spec.joints[:7] == ("body_joint_1", *(f"lleg_joint_{i}" for i in range(1, 7)))
    assert spec.model_file.is_file() and spec.scene_file.is_file()
    with pytest.raises(ConfigError, match="one of: g1, hoap2") as e:
        get_robot("nosuchrobot")
    assert e.value.key == "robot.name"


def test_missing_file_is_data_error(tmp_path: Path):
    bad = dataclasses.replace(get_robot("hoap2"), scene_file=tmp_path / "nope.xml")
    with pytest.raises(DataError, match="nope.xml"):
        load_robot(bad)


def test_joint_names_and_mass_agree(robot):
    m, pm = robot.mj_model, robot.pin_model
    mj_names = {m.joint(i).name for i in range(m.njnt)}
    assert mj_names == {"root", *robot.spec.joints}
    assert m.jnt_type[m.joint("root").id] == mujoco.mjtJoint.mjJNT_FREE
    assert set(pm.names[1:]) == {"root", *robot.spec.joints}
    assert pm.joints[pm.getJointId("root")].shortname() == "JointModelFreeFlyer"
    assert (m.nq, m.nv, m.nu, pm.nq, pm.nv) == (32, 31, 25, 32, 31)
    assert {m.actuator(i).name for i in range(m.nu)} == set(robot.spec.joints)
    pin_mass = sum(inertia.mass for inertia in pm.inertias)
    assert robot.total_mass() == pytest.approx(7.16, abs=0.05)
    assert abs(pin_mass - robot.total_mass()) < 1e-12


def test_com_and_angular_momentum_agree(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    worst_com = worst_h = 0.0
    for _ in range(20):
        d.qpos[:], d.qvel[:] = random_state(robot, rng)
        mujoco.mj_forward(m, d)
        com_mj = d.subtree_com[robot.base_body_id].copy()
        h_mj = robot.angular_momentum_mj(d)
        h_pin = robot.centroidal_angular_momentum_pin(d.qpos, d.qvel)
        worst_com = max(worst_com, np.linalg.norm(robot.com_pin(d.qpos) - com_mj) / np.linalg.norm(com_mj))
        worst_h = max(worst_h, np.linalg.norm(h_pin - h_mj) / np.linalg.norm(h_mj))
    assert worst_com < 1e-8
    assert worst_h < 1e-8


def test_free_joint_velocity_convention(robot):
    """MuJoCo free joint: qvel[0:3] world-frame origin velocity, qvel[3:6] body-frame angular velocity."""
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = random_state(robot, np.random.default_rng(1))
    mujoco.mj_forward(m, d)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBody(m, d, jp, jr, robot.base_body_id)
    rot = d.xmat[robot.base_body_id].reshape(3, 3)
    np.testing.assert_allclose(jp @ d.qvel, d.qvel[0:3], atol=1e-12)
    np.testing.assert_allclose(jr @ d.qvel, rot @ d.qvel[3:6], atol=1e-12)
    # Pinocchio's base spatial velocity is local: linear = R^T v_world, angular = w_local.
    q, v = robot.mj_to_pin(d.qpos, d.qvel)
    np.testing.assert_allclose(v[0:3], rot.T @ d.qvel[0:3], atol=1e-12)
    np.testing.assert_allclose(q[3:7], d.qpos[[4, 5, 6, 3]] / np.linalg.norm(d.qpos[3:7]), atol=1e-12)
    np.testing.assert_allclose(robot.joint_vector(d.qpos), q[[robot.pin_q_idx[n] for n in robot.spec.joints]])


def test_kinematic_lengths(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(2)
    for _ in range(5):  # distances between joint centres do not depend on the configuration
        d.qpos[:], _ = random_state(robot, rng)
        mujoco.mj_kinematics(m, d)
        for s in "lr":
            dist = lambda a, b: np.linalg.norm(d.body(a).xpos - d.body(b).xpos)  # noqa: E731
            assert dist(f"{s}leg_link1", f"{s}leg_link4") == pytest.approx(0.100, abs=1e-9)
            assert dist(f"{s}leg_link4", f"{s}leg_link5") == pytest.approx(0.100, abs=1e-9)
            assert dist(f"{s}arm_link1", f"{s}arm_link4") == pytest.approx(0.101, abs=1e-9)
            assert dist(f"{s}arm_link4", f"{s}arm_link5") == pytest.approx(0.100, abs=1e-9)
            sole = np.linalg.norm(d.site(f"{s}foot_sole").xpos - d.body(f"{s}leg_link6").xpos)
            assert sole == pytest.approx(0.035, abs=1e-9)
            for hip in ("1", "3", "2"):  # hip yaw, pitch and roll meet at the hip centre
                np.testing.assert_allclose(d.body(f"{s}leg_link{hip}").xpos, d.body(f"{s}leg_link1").xpos)
    # Fixed offsets in the parent frames.
    sign = {"l": 1.0, "r": -1.0}
    for s in "lr":
        np.testing.assert_allclose(m.body(f"{s}leg_link1").pos, [-0.034, sign[s] * 0.039, -0.055])
        np.testing.assert_allclose(m.body(f"{s}arm_link1").pos, [-0.034, sign[s] * 0.0995, 0.090])
        assert m.body(f"{s}arm_link1").parentid == m.body("torso").id
    np.testing.assert_allclose(m.body("head_link1").pos, [-0.034, 0, 0.090])
    np.testing.assert_allclose(m.body("head_link2").pos, [0, 0, 0.081])


def test_joint_ranges_axes_and_actuators(robot):
    m, pm = robot.mj_model, robot.pin_model
    for n in robot.spec.joints:
        lo, hi = spec_range(n)
        j, a = m.joint(n), m.actuator(n)
        np.testing.assert_allclose(j.range, [lo, hi], err_msg=n)
        np.testing.assert_allclose(a.ctrlrange, [lo, hi], err_msg=n)
        assert m.jnt_limited[j.id] and m.actuator_ctrllimited[a.id]
        assert a.trnid[0] == j.id
        np.testing.assert_allclose(a.gainprm[0], 300.0)
        np.testing.assert_allclose(a.biasprm[:3], [0.0, -300.0, -2.0])  # kp 300, kv 2
        np.testing.assert_allclose(a.forcerange, [-9.0, 9.0])
        assert j.armature[0] == 0.01 and j.damping[0] == 0.05
        iq = robot.pin_q_idx[n]
        np.testing.assert_allclose([pm.lowerPositionLimit[iq], pm.upperPositionLimit[iq]], [lo, hi])
    axes = {"1": [0, 0, 1], "3": [0, 1, 0], "2": [1, 0, 0], "4": [0, 1, 0], "5": [0, 1, 0], "6": [1, 0, 0]}
    for s in "lr":
        for k, ax in axes.items():
            np.testing.assert_allclose(m.joint(f"{s}leg_joint_{k}").axis, ax)
    assert m.opt.timestep == 0.001 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_sign_conventions(robot):
    """Knee + bends the foot back, hip pitch - swings the thigh forward, flat foot at home, mirroring."""
    m = robot.mj_model
    d = mujoco.MjData(m)

    def pose(**angles: float) -> mujoco.MjData:
        d.qpos[:] = m.qpos0
        for n, v in angles.items():
            d.qpos[robot.mj_qpos_adr[n]] = v
        mujoco.mj_kinematics(m, d)
        return d

    x0 = pose().body("lleg_link5").xpos[0]
    assert pose(lleg_joint_4=0.5).body("lleg_link5").xpos[0] < x0 - 0.04
    assert pose(lleg_joint_3=-0.5).body("lleg_link4").xpos[0] > x0 + 0.04
    assert pose(larm_joint_1=0.5).body("larm_link4").xpos[0] > m.body("larm_link1").pos[0] + 0.04
    assert pose(larm_joint_4=-0.5).body("larm_link5").xpos[0] > m.body("larm_link1").pos[0] + 0.04
    y = pose(lleg_joint_2=0.3, rleg_joint_2=-0.3, larm_joint_2=0.3, rarm_joint_2=-0.3)
    for b in ("leg_link5", "arm_link4"):
        left, right = y.body("l" + b).xpos, y.body("r" + b).xpos
        np.testing.assert_allclose(left * [1, -1, 1], right, atol=1e-12)
    assert y.body("larm_link4").xpos[1] > 0.0995 + 0.02  # positive left shoulder roll = arm out
    d.qpos[:] = robot.home_qpos()
    mujoco.mj_kinematics(m, d)
    for s in "lr":  # home: soles flat on z = 0, directly under the hips
        np.testing.assert_allclose(d.site(f"{s}foot_sole").xmat.reshape(3, 3), np.eye(3), atol=1e-12)
        assert abs(d.site(f"{s}foot_sole").xpos[2]) < 1e-5
        np.testing.assert_allclose(d.site(f"{s}foot_sole").xpos[:2], d.body(f"{s}leg_link1").xpos[:2],
                                   atol=1e-12)


def test_home_stands_still_for_5s(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(robot.spec.home_key).id)
    np.testing.assert_allclose(d.ctrl, robot.ctrl_vector(robot.joint_vector(d.qpos)))
    z0 = d.qpos[2]
    mujoco.mj_step(m, d, nstep=5000)  # 5 s at 1 kHz
    assert warnings_of(d) == {}
    up = d.xmat[m.body("torso").id].reshape(3, 3)[:, 2]
    tilt = np.arccos(np.clip(up[2], -1.0, 1.0))
    assert tilt < 0.01
    assert 0.0 <= z0 - d.qpos[2] < 0.005
    assert np.linalg.norm(d.qpos[:2]) < 0.002
    # Sensors: both feet carry the weight, gyro still, accelerometer reads +g upward.
    weight = robot.total_mass() * 9.81
    fl, fr = (float(d.sensor(s).data[0]) for s in robot.spec.foot_touch_sensors)
    assert fl + fr == pytest.approx(weight, rel=0.02)
    assert fl == pytest.approx(fr, rel=0.1)
    assert np.linalg.norm(d.sensor(robot.spec.gyro_sensor).data) < 1e-3
    np.testing.assert_allclose(d.sensor(robot.spec.acc_sensor).data, [0, 0, 9.81], atol=0.1)
    q25 = np.array([d.sensor(f"pos_{n}").data[0] for n in robot.spec.joints])
    np.testing.assert_allclose(q25, robot.joint_vector(d.qpos), atol=1e-4)  # sensors lag one step


def test_steps_1s_under_noise_without_warnings(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(robot.spec.home_key).id)
    home = d.ctrl.copy()
    rng = np.random.default_rng(3)
    lo, hi = m.actuator_ctrlrange.T
    for _ in range(1000):
        d.ctrl[:] = np.clip(home + rng.normal(0.0, 0.05, m.nu), lo, hi)
        mujoco.mj_step(m, d)
    assert warnings_of(d) == {}
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert d.qpos[2] > 0.25  # still standing


def test_bad_state_shapes(robot):
    with pytest.raises(DataError, match="qpos"):
        robot.joint_vector(np.zeros(5))
    with pytest.raises(DataError, match="q25"):
        robot.set_joints(robot.home_qpos(), np.zeros(24))
    assert isinstance(robot.pin_model, pin.Model)


def test_scene_file_is_the_robot_file_plus_the_scene_and_loads_in_plain_pinocchio():
    """scene.xml is generated from hoap2.xml (Pinocchio does not follow <include>): in sync, and loadable."""
    import mujoco
    import pinocchio as pin

    from hoapexp.robot.registry import get_robot
    from hoapexp.robot.scene import make_scene

    spec = get_robot("hoap2")
    assert spec.scene_file.read_text() == make_scene(spec.model_file.read_text(), spec.model_file.name), (
        "robots/hoap2/scene.xml is stale: run `python -m hoapexp.robot.scene`")
    pm = pin.buildModelFromMJCF(str(spec.scene_file))
    hinges = [pm.names[i] for i in range(1, pm.njoints) if pm.joints[i].shortname() != "JointModelFreeFlyer"]
    assert sorted(hinges) == sorted(spec.joints)
    assert pm.joints[1].shortname() == "JointModelFreeFlyer"
    assert abs(pin.computeTotalMass(pm) - 7.16) < 0.05
    mm = mujoco.MjModel.from_xml_path(str(spec.scene_file))
    assert mm.nu == 25 and mm.nq == 32
    assert mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0
    assert mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_CAMERA, "track") >= 0
