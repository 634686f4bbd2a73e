"""Walking pattern generator: preview control, footsteps, swing, leg IK against MuJoCo and Pinocchio FK."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hoapexp.errors import ConfigError, DataError
from hoapexp.gait.body import Body
from hoapexp.gait.footsteps import LEFT, RIGHT, StepParams, footstep_targets, step_phases, zmp_reference
from hoapexp.gait.ik import LegGeometry, leg_fk, leg_ik
from hoapexp.gait.kick import KickParams, kick_swing
from hoapexp.gait.preview import preview_com, preview_gains
from hoapexp.gait.swing import step_swing, waypoint_path
from hoapexp.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("hoap2")


# ---------------------------------------------------------------- preview control
def test_preview_tracks_zmp_reference():
    dt, zc = 0.005, 0.23
    phases = step_phases("walk", 8, np.array([[0, 0.039, 0], [0, -0.039, 0]]), StepParams())
    ref = zmp_reference(phases, dt)
    com, zmp = preview_com(ref, dt, zc)
    c, acc = com[:, :, 0], com[:, :, 2]
    # the model's ZMP, and the ZMP recomputed from the COM path by finite differences, follow the reference
    fd = c - zc / 9.81 * np.gradient(np.gradient(c, dt, axis=0), dt, axis=0)
    assert np.abs(zmp - ref).mean() < 2e-3
    assert np.abs(fd - ref)[2:-2].mean() < 2e-3
    np.testing.assert_allclose(zmp, c - zc / 9.81 * acc, atol=1e-12)
    # the COM ends at rest over the final ZMP (between the feet), 0.24 m ahead
    np.testing.assert_allclose(c[-1], ref[-1], atol=2e-3)
    assert abs(c[-1, 0] - 0.24) < 2e-3
    # the COM sways less than the ZMP (it stays between the feet)
    assert np.ptp(c[:, 1]) < np.ptp(ref[:, 1])


def test_preview_gains_and_bad_input():
    g = preview_gains(0.005, 0.23, preview_time=1.0)
    assert g.Gd.shape == (200,) and g.Gi > 0
    assert abs(g.Gd[-1]) < 1e-2 * abs(g.Gd).max()  # the preview gains decay: the horizon is long enough
    with pytest.raises(ConfigError):
        preview_gains(0.0, 0.23)
    with pytest.raises(DataError):
        preview_com(np.full((10, 2), np.nan), 0.005, 0.23)


# ---------------------------------------------------------------- footsteps and swing
def test_footsteps_lead_foot_and_closing():
    feet = np.array([[0, 0.039, 0], [0, -0.039, 0]])
    p = StepParams()
    walk = footstep_targets("walk", 4, feet, p)
    assert [s for s, _ in walk] == [LEFT, RIGHT, LEFT, RIGHT, LEFT]
    assert walk[-1][1][0] == pytest.approx(walk[-2][1][0]) == pytest.approx(4 * p.step_length)
    right = footstep_targets("side_step_right", 4, feet, p)
    assert [s for s, _ in right] == [RIGHT, LEFT, RIGHT, LEFT]  # the leading foot moves first
    assert right[-1][1][1] == pytest.approx(0.039 - 2 * p.lateral_step)
    turn = footstep_targets("turn_left", 3, feet, p)
    assert turn[0][0] == LEFT and turn[-1][1][2] == pytest.approx(2 * p.yaw_per_step)
    # the feet (0.095 x 0.065 boxes) never overlap: after each step of a turn, every corner of the left
    # foot lies left of the right foot's inner edge, in the right foot's frame
    corners = np.array([[sx * 0.0475, sy * 0.0325] for sx in (-1, 1) for sy in (-1, 1)])
    gaps = []
    for kind in ("turn_left", "turn_right"):
        now = feet.copy()
        for side, pose in footstep_targets(kind, 6, feet, p):
            now[side] = pose
            (xl, yl, al), (xr, yr, ar) = now
            c = corners @ np.array([[np.cos(al), np.sin(al)], [-np.sin(al), np.cos(al)]]) + [xl, yl]
            in_r = (c - [xr, yr]) @ np.array([[np.cos(ar), -np.sin(ar)], [np.sin(ar), np.cos(ar)]])
            gaps.append(in_r[:, 1].min() - 0.0325)
    assert min(gaps) > 0, gaps
    with pytest.raises(ConfigError):
        footstep_targets("moonwalk", 4, feet, p)
    with pytest.raises(ConfigError):
        StepParams(double_support_ratio=0.95).validate()


def test_swing_lifts_and_lands():
    s = np.linspace(0, 1, 501)
    tr = step_swing(np.array([0, 0.04, 0]), np.array([0.06, 0.04, 0.2]), s, lift=0.025)
    assert tr[:, 2].max() == pytest.approx(0.025, abs=1e-4) and tr[0, 2] == 0 and abs(tr[-1, 2]) < 1e-12
    np.testing.assert_allclose(tr[-1, [0, 1, 3]], [0.06, 0.04, 0.2], atol=1e-12)
    assert np.all(tr[s < 0.1, 0] == 0)  # rises before it moves
    with pytest.raises(ConfigError):
        step_swing(np.zeros(3), np.ones(3), s, lift=0.01)
    k = kick_swing(np.array([0, -0.039, 0]), s, KickParams())
    assert k[:, 0].min() == pytest.approx(-0.03, abs=1e-6) and k[:, 0].max() == pytest.approx(0.08, abs=1e-6)
    with pytest.raises(ConfigError):
        waypoint_path(np.zeros((3, 2)), np.array([0, 0.7, 0.5]), s)


# ---------------------------------------------------------------- leg IK
def _random_legs(rng, n):
    return np.column_stack(
        [
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-1.0, 0.3, n),
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(0.3, 1.8, n),
            rng.uniform(-0.8, 0.5, n),
            rng.uniform(-0.35, 0.35, n),
        ]
    )


@pytest.mark.parametrize("side", ["left", "right"])
def test_ik_round_trips_mujoco_and_pinocchio_fk(robot, side):
    m = robot.mj_model
    d = mujoco.MjData(m)
    geom = Body(robot).geometry
    rng = np.random.default_rng(1)
    q6 = _random_legs(rng, 40)
    if side == "right":  # mirrored roll/yaw ranges
        q6[:, [0, 2, 5]] *= -1
    pre = "lleg_joint_" if side == "left" else "rleg_joint_"
    names = [pre + i for i in "132456"]  # IK order: yaw, pitch, roll, knee, ankle pitch, ankle roll
    site = m.site(("l" if side == "left" else "r") + "foot_sole").id
    pm, pd = robot.pin_model, robot.pin_model.createData()
    fid = pm.getFrameId(("l" if side == "left" else "r") + "foot_sole")
    pos, rot = np.empty((40, 3)), np.empty((40, 3, 3))
    for i in range(40):
        qpos = robot.home_qpos()
        qpos[0:3] = 0
        qpos[3:7] = (1, 0, 0, 0)
        for n, v in zip(names, q6[i], strict=True):
            qpos[robot.mj_qpos_adr[n]] = v
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        pos[i], rot[i] = d.site_xpos[site], d.site_xmat[site].reshape(3, 3)
        # Pinocchio agrees on the same pose
        qp, _ = robot.mj_to_pin(qpos, np.zeros(m.nv))
        pin.framesForwardKinematics(pm, pd, qp)
        np.testing.assert_allclose(pd.oMf[fid].translation, pos[i], atol=1e-9)
        np.testing.assert_allclose(pd.oMf[fid].rotation, rot[i], atol=1e-9)
    fk_pos, fk_rot = leg_fk(q6, side, geom)
    np.testing.assert_allclose(fk_pos, pos, atol=1e-9)
    np.testing.assert_allclose(fk_rot, rot, atol=1e-9)
    q_ik, ok = leg_ik(pos, rot, side, geom)
    assert ok.all()
    np.testing.assert_allclose(q_ik, q6, atol=1e-6)


def test_ik_clamps_unreachable_knee():
    geom = LegGeometry()
    q, ok = leg_ik(np.array([[-0.034, 0.039, -0.40]]), np.eye(3)[None], "left", geom, knee_min=0.2)
    assert not ok[0] and q[0, 3] == pytest.approx(0.2) and np.isfinite(q).all()


def test_kick_phases_put_the_weight_on_the_support_foot():
    from hoapexp.gait.kick import kick_phases

    feet = np.array([[0, 0.039, 0], [0, -0.039, 0]])
    ph = kick_phases(feet, KickParams(foot="right"))
    assert [p.kind for p in ph] == ["double", "single", "double", "double"]
    single = ph[1]
    assert single.swing == RIGHT and single.motion == "kick"
    np.testing.assert_allclose(single.zmp0, [0, 0.039])  # over the left (support) sole
    np.testing.assert_allclose(ph[0].zmp0, [0, 0]) and np.testing.assert_allclose(ph[-1].zmp1, [0, 0])
    with pytest.raises(ConfigError):
        kick_phases(feet, KickParams(reach=0.02))
