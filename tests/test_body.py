"""The legs read from the model (hoapexp.gait.body): chains, roles, forward and inverse kinematics against
MuJoCo and the closed form, the size, and the dynamics filter of the pattern generator on both robots."""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pytest

from hoapexp.gait.body import REFERENCE_LEG, Body
from hoapexp.gait.generator import GaitGenerator
from hoapexp.gait.ik import LegGeometry
from hoapexp.robot import load_robot


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


@pytest.fixture(scope="module", params=["hoap2", "g1"])
def robot(request, tmp_path_factory, monkeypatch_module):
    monkeypatch_module.setenv("HOAPEXP_CACHE", str(tmp_path_factory.mktemp("cache")))
    return load_robot(request.param)


def test_legs_are_found_from_the_feet_with_roles_from_their_axes(robot):
    body = Body(robot)
    for side, prefix in ((0, ("lleg", "left")), (1, ("rleg", "right"))):
        names = body.joint_names(side)
        assert len(names) == 6 and all(n.startswith(prefix) for n in names)
    if robot.spec.name == "hoap2":
        assert body.joint_names(0) == tuple(f"lleg_joint_{i}" for i in (1, 3, 2, 4, 5, 6))
        assert body.role(0, "ankle_pitch") == "lleg_joint_5" and body.role(1, "hip_yaw") == "rleg_joint_1"
        # the closed form applies, with the MJCF's numbers (robots/hoap2/README.md); the reference leg is
        # HOAP-2's
        assert body.geometry == LegGeometry((-0.034, 0.039, -0.055), 0.1, 0.1, 0.035) and body.scale == 1.0
        assert body.leg_length == REFERENCE_LEG
    else:
        assert body.geometry is None  # the G1's hip axes do not meet: Newton's method
        assert body.role(0, "knee") == "left_knee_joint"
        assert body.role(1, "hip_roll") == "right_hip_roll_joint"
        assert 3.0 < body.scale < 3.4


def test_chain_kinematics_match_mujoco(robot):
    """The sole's pose in the pelvis frame from the chain equals MuJoCo's at random postures."""
    body, m = Body(robot), robot.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for _ in range(10):
        qpos, _ = robot.random_state(rng)
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        Rb, pb = d.xmat[robot.base_body_id].reshape(3, 3), d.xpos[robot.base_body_id]
        q = robot.joint_vector(qpos)
        for side in (0, 1):
            leg = body.legs[side]
            p, R = leg.fk(q[[robot.spec.joints.index(n) for n in leg.names]][None])
            site = robot.spec.foot_sites[side]
            np.testing.assert_allclose(p[0], Rb.T @ (d.site(site).xpos - pb), atol=1e-12)
            np.testing.assert_allclose(R[0], Rb.T @ d.site(site).xmat.reshape(3, 3), atol=1e-12)


def test_newton_ik_reaches_the_poses_and_the_closed_form_agrees(robot):
    body = Body(robot)
    rng = np.random.default_rng(5)
    for side in (0, 1):
        leg = body.legs[side]
        target = np.clip(leg.q0 + rng.normal(0.0, 0.15, (300, 6)), leg.lo, leg.hi)
        p, R = leg.fk(target)
        q, ok = leg.ik(p, R)
        assert ok.all()
        p2, R2 = leg.fk(q)
        np.testing.assert_allclose(p2, p, atol=1e-8)
        np.testing.assert_allclose(R2, R, atol=1e-8)
        # out of reach: flagged, not NaN
        q_far, ok_far = leg.ik(p[:3] * 3.0, R[:3])
        assert not ok_far.any() and np.isfinite(q_far).all()
        if body.geometry is not None:
            qc, okc = body.ik(side, p, R)
            assert okc.all()
            np.testing.assert_allclose(qc, q, atol=1e-7)


def test_stance_height_bends_the_knee_as_asked(robot):
    body = Body(robot)
    for bend in (0.6, 1.0):
        h = body.stance_height(bend)
        hip = body.hip(0)
        q, ok = body.legs[0].ik(np.array([[hip[0], hip[1], -h]]), np.eye(3)[None])
        assert ok.all() and q[0, body.legs[0].roles["knee"]] == pytest.approx(bend, abs=1e-6)


def test_the_plans_multibody_zmp_is_brought_to_its_reference(robot, caplog):
    """The plan's own ZMP (Pinocchio, the whole planned motion) strays from the reference on the G1 by
    more than half its sole's width; the correction brings it within a quarter of it, on both robots."""
    half = 0.035 if robot.spec.name == "g1" else 0.0325  # the soles' half-widths
    errs = {}
    for passes in (0, 4):
        g = GaitGenerator(robot, whole_body=True, zmp_passes=passes)
        with caplog.at_level(logging.ERROR):
            g.generate(["walk"], 4)
        errs[passes] = g.zmp_error_
    assert errs[4] < 0.25 * half and errs[4] < 0.5 * errs[0]
    if robot.spec.name == "g1":
        assert errs[0] > 0.5 * half
    plain = GaitGenerator(robot)
    plain.generate(["walk"], 1)
    assert plain.zmp_error_ is None and plain.servo_offset_ is None  # the kinematic plan as it is


def test_servo_offsets_hold_the_plan_standing(robot):
    """Standing on the plan's first posture, the targets offset by the servos' deflection under gravity
    bring the legs closer to the plan than the kinematic plan's targets: within half their error (the feet's
    share of the weight is the plan's, their internal squeeze is not modelled)."""
    from hoapexp.gait.footsteps import support
    from hoapexp.sim.simulator import Simulator

    g = GaitGenerator(robot, whole_body=True)
    tr = g.generate(["walk"], 1)
    k = 1500  # standing, the blend from home done
    q = np.tile(tr.q_plan[k], (2, 1))
    pelvis = np.tile(tr.pelvis[k], (2, 1))
    idx = np.arange(2)
    w = support(tr.phases, tr.dt, np.array([k, k]), tr.zmp_ref[[k, k]], tr.feet[[k, k]][:, :, [0, 1, 3]])["w"]
    off = g.dynamics.servo_offsets(q, pelvis, idx, 0.005, w)[0]
    legs = [robot.spec.joints.index(n) for s in (0, 1) for n in g.body.joint_names(s)]
    err = {}
    for name, target in (("plain", tr.q_plan[k] - off), ("offset", tr.q_plan[k])):
        sim = Simulator(robot)
        sim.reset()
        base = tr.q_plan[k] - off  # the kinematic posture
        ramp = np.linspace(0, 1, 500)[:, None]
        for cmd in sim.robot.joint_vector(sim.robot.home_qpos()) * (1 - ramp) + target * ramp:
            sim.step(cmd)
        for _ in range(1000):
            obs = sim.step(target)
        err[name] = float(np.abs(obs.q[legs] - base[legs]).max())
    print(robot.spec.name, err)
    assert err["offset"] < 0.5 * err["plain"]


def test_the_g1_walks_its_plan_only_with_its_whole_body_dynamics(tmp_path, monkeypatch):
    """Six steps open loop in MuJoCo: the kinematic plan falls, the plan corrected by its whole-body
    dynamics walks them (benchmarks/bench_robots.py has the figures)."""
    from hoapexp.sim.simulator import Simulator

    monkeypatch.setenv("HOAPEXP_CACHE", str(tmp_path))
    g1 = load_robot("g1")
    fell = {}
    for whole in (False, True):
        g = GaitGenerator(g1, whole_body=whole)
        tr = g.generate(["walk"], 6)
        sim = Simulator(g1)
        rec = sim.run(tr.q_cmd, record_every=50, progress=False)
        fell[whole] = sim.fallen
        if not sim.fallen:
            assert rec.base_pos[-1, 0] - rec.base_pos[0, 0] > 0.5 * 6 * g.step.step_m
    assert fell == {False: True, True: False}
