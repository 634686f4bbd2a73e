"""Balance feedback for the pattern generator's walk: the plan's joint targets corrected every 5 ms from the
robot's measured state, closed-loop in the simulation (:meth:`hoapexp.sim.simulator.Simulator.run`,
``feedback=``).

The method is capture-point foot placement on the linear inverted pendulum (LIPM): Pratt et al., "Capture
point: a step toward humanoid push recovery", Humanoids 2006, with the divergent component of motion (DCM)
of Englsberger, Ott and Albu-Schaeffer, "Three-dimensional bipedal walking control based on divergent
component of motion", IEEE T-RO 31(2), 2015, and the ankle damping of Kajita et al., "Biped walking
stabilization based on linear inverted pendulum tracking", IROS 2010. Every update:

1. **Anchor** the plan on the feet that carry the weight (the plan's support weights), so that drift and
   slip of the whole walk are not errors: the plan's ZMP, COM and DCM are read relative to where those feet
   are.
2. **DCM error** ``e = xi - xi_ref``, ``xi = c + c' / omega`` (``omega = sqrt(g / zc)``, zc the preview
   controller's COM height; c, c' the whole body's COM and its velocity in the simulation's state).
3. **What the soles cannot absorb**: the ZMP that would bring the error back at rate omega is
   ``p = p_ref + 2 e``; the part of it outside the support polygon of the feet on the ground (each sole less
   ``zmp_margin``), halved back to a DCM error, is what the ankles cannot hold.
4. **Foot placement**: in the single support of a step (not a kick) that part, grown to the swing foot's
   touchdown (``exp(omega t_left)``, the LIPM's divergence), moves the swing foot's landing point, within
   the swing leg's reach (half the thigh) and never across the stance foot. The offset is moved while the
   foot travels over the floor and stays with the foot until it swings again. Sagittally the walk's COM
   travels with the feet, so a step placed further forward or back moves the rest of the walk with it:
   the next landing keeps the stance foot's forward offset and the pelvis follows the forward offset of
   the feet carrying the weight. Sideways the body sways between the feet about a line the plan keeps, so
   a step placed wider widens the support without moving the sway: the pelvis keeps its plan and the next
   landing returns to the plan's line.
5. **Ankle damping**: each supporting ankle's pitch and roll take the gyro's rate about the foot's axes
   times ``damping = 2 m zc^2 omega / kp`` (the pendulum's critical damping over the servo's stiffness kp),
   weighted by the foot's share of the support.

The landing offsets become joint offsets through each leg's Jacobian of the plan's posture (the leg IK
linearised), relative to the pelvis (item 4). Every gain comes from the model
(:meth:`BalanceGains.from_model`); none is fitted to a walk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hoapexp.errors import DataError, require
from hoapexp.gait.body import Body, sole_half_size
from hoapexp.gait.footsteps import support
from hoapexp.gait.preview import GRAVITY
from hoapexp.robot.loader import LoadedRobot

#: the part of a single support phase in which the swing foot travels over the floor (lift-off to
#: touchdown), where its landing point may move
_SWING_SPAN = (0.1, 0.85)


@dataclass(frozen=True)
class BalanceGains:
    """The feedback's numbers, all from the robot's model (see the module doc).

    omega: the LIPM's natural frequency sqrt(g / zc), 1/s; damping: the ankles' gyro gain, rad per rad/s;
    dt: the update interval, s; zmp_margin: how far inside a sole's edge the ankles can hold the ZMP, m;
    max_step: bound of a landing offset (half the thigh), m; min_gap: how close the swing foot may pass the
    stance foot's side, m (zmp_margin and min_gap are given for the reference leg and scaled to the robot's,
    :mod:`hoapexp.gait.body`)."""

    omega: float
    damping: float
    dt: float
    zmp_margin: float
    max_step: float
    min_gap: float

    @classmethod
    def from_model(cls, robot: LoadedRobot, zc: float, dt: float, body: Body | None = None) -> BalanceGains:
        require(zc > 0, "zc", zc, "a positive COM height in metres")
        omega = math.sqrt(GRAVITY / zc)
        body = body or Body(robot)
        kp = float(robot.mj_model.actuator_gainprm[robot.mj_actuator_id[body.role(0, "ankle_pitch")], 0])
        return cls(omega=omega, damping=2.0 * robot.total_mass() * zc**2 * omega / kp, dt=dt,
                   zmp_margin=0.005 * body.scale, max_step=0.5 * body.thigh, min_gap=0.004 * body.scale)


def leg_jacobians(body: Body, side: int, q_leg: np.ndarray) -> tuple:
    """Sole positions (N, 3) relative to the pelvis and inverse Jacobians (N, 6, 6) of leg ``side`` at
    postures (N, 6) (pelvis to foot): the joint change for a change (position, rotation vector) of the
    sole's pose."""
    p, _, J = body.legs[side].jacobian(q_leg)
    return p, np.linalg.inv(J)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _along(v: np.ndarray, yaw: float) -> np.ndarray:
    """The part of a horizontal offset v (2,) along heading ``yaw`` (the sagittal part)."""
    f = np.array([math.cos(yaw), math.sin(yaw)])
    return f * float(f @ v)


class BalanceFeedback:
    """Closed-loop balance of a planned walk (:class:`hoapexp.gait.generator.GaitTrajectory`) in MuJoCo.

    Args:
        plan: the pattern generator's trajectory (its targets, ZMP, COM, feet, pelvis and phases).
        zc: the preview controller's COM height (m), :meth:`GaitGenerator.com_height`.
        robot: the robot the plan was made for (its nominal model: the gains and the legs' geometry).
        every: physics steps per update (5: the preview controller's 5 ms at 1 ms).
    The simulator calls :meth:`start` after its reset and :meth:`update` every ``every`` steps; its model
    may differ from ``robot``'s (a perturbed robot the feedback does not know).
    """

    def __init__(self, plan, zc: float, robot: LoadedRobot, every: int = 5):
        require(isinstance(every, int) and every >= 1, "every", every, "an integer >= 1")
        if not plan.phases:
            raise DataError("balance feedback", "the plan has no support phases")
        self.plan, self.robot, self.every = plan, robot, every
        self.body = Body(robot)
        self.gains_ = BalanceGains.from_model(robot, zc, every * plan.dt, self.body)
        p = plan
        idx = np.arange(0, p.n_samples, every)
        self._idx = idx
        names = list(p.joint_names)
        self._leg_cols = np.array([[names.index(n) for n in self.body.joint_names(s)] for s in (0, 1)])
        self._ankle = np.array([[self.body.legs[s].roles[r] for r in ("ankle_pitch", "ankle_roll")]
                                for s in (0, 1)])
        self._zmp, self._com = p.zmp_ref[idx], p.com[idx]
        self._comv = np.gradient(p.com, p.dt, axis=0)[idx]
        self._feet = p.feet[idx][:, :, [0, 1, 3]]
        self._yaw = p.pelvis[idx, 3]
        self._jinv = np.stack([leg_jacobians(self.body, side, p.q_cmd[idx][:, cols])[1]
                               for side, cols in enumerate(self._leg_cols)], axis=1)
        self._sup = support(p.phases, p.dt, idx, self._zmp, self._feet)

    def start(self, sim) -> None:
        """Bind to a simulator just reset and clear the feedback's state."""
        m, spec = sim.model, self.robot.spec
        if list(sim.joint_names) != list(self.plan.joint_names):
            raise DataError("balance feedback", "the simulator's joints are not the plan's")
        self._d, self._m = sim.data, m
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, spec.gyro_sensor)
        self._gyro = int(m.sensor_adr[sid])
        self._sole = np.array([m.site(n).id for n in spec.foot_sites])
        self._imu = m.site(spec.imu_site).id
        self._base = self.robot.base_body_id
        self._half = np.array([sole_half_size(m, int(m.site_bodyid[i])) for i in self._sole])
        self._off = np.zeros((2, 2))  # each foot's landing offset (world)

    def update(self, k: int) -> np.ndarray:
        """(J,) joint target offsets for physics steps k .. k + every - 1 (plan sample k)."""
        i = min(k // self.every, len(self._idx) - 1)
        G, d, sup = self.gains_, self._d, self._sup
        w, sw = sup["w"][i], int(sup["swing"][i])
        P = d.site_xpos[self._sole]
        R = d.site_xmat[self._sole].reshape(2, 3, 3)
        yaw_f = np.arctan2(R[:, 1, 0], R[:, 0, 0])
        if sw >= 0:
            u = np.zeros(2)
            if sup["stepping"][i]:
                u = self._uncaptured(i, w, P, yaw_f, sw) * math.exp(G.omega * sup["t_left"][i])
            self._place(i, sw, u, yaw_f[1 - sw])
        out = self._joints(i, w)
        self._damp(out, w, yaw_f)
        return out

    def _uncaptured(self, i: int, w: np.ndarray, P: np.ndarray, yaw_f: np.ndarray, sw: int) -> np.ndarray:
        """Items 1-3 of the module doc: the part (2,) of the DCM error that the soles on the ground cannot
        absorb, world frame, with the plan anchored on the feet carrying the weight (``w``)."""
        fp = self._feet[i]
        psi = float(w @ _wrap(yaw_f - fp[:, 2]))
        cs, sn = math.cos(psi), math.sin(psi)
        f_plan, f_meas, Rz = w @ fp[:, :2], w @ P[:, :2], np.array([[cs, -sn], [sn, cs]])
        om = self.gains_.omega
        zmp_ref = f_meas + Rz @ (self._zmp[i] - f_plan)
        xi_ref = f_meas + Rz @ (self._com[i] - f_plan) + Rz @ self._comv[i] / om
        mujoco.mj_subtreeVel(self._m, self._d)
        e = self._d.subtree_com[self._base, :2] + self._d.subtree_linvel[self._base, :2] / om - xi_ref
        p = zmp_ref + 2.0 * e
        return 0.5 * (p - self._clip_support(p, P, yaw_f, np.arange(2) != sw))

    def _place(self, i: int, sw: int, u: np.ndarray, yaw: float) -> None:
        """Move the swing foot's landing offset towards the stance foot's forward offset plus ``u`` (within
        reach) while the foot travels (a kick's or an undisturbed step's swing foot returns to the stance
        foot's forward offset)."""
        target = _along(self._off[1 - sw], yaw) + self._reach(u, yaw, 1 - sw)
        s, t_left = self._sup["s"][i], self._sup["t_left"][i]
        lo, hi = _SWING_SPAN
        if lo <= s <= hi:
            left = max((hi - s) * t_left / max(1 - s, 1e-9), self.gains_.dt)
            self._off[sw] += min(1.0, self.gains_.dt / left) * (target - self._off[sw])

    def _reach(self, u: np.ndarray, yaw: float, stance: int) -> np.ndarray:
        """A landing offset (2,) bounded by the swing leg's reach and, sideways, by the stance foot."""
        G = self.gains_
        cs, sn = math.cos(yaw), math.sin(yaw)
        fwd = float(np.clip(cs * u[0] + sn * u[1], -G.max_step, G.max_step))
        outward = 1.0 if stance == 1 else -1.0  # the swing foot's outer side: +y for the left foot
        lat = outward * float(np.clip(outward * (-sn * u[0] + cs * u[1]), -G.min_gap, G.max_step))
        return np.array([cs * fwd - sn * lat, sn * fwd + cs * lat])

    def _clip_support(self, p: np.ndarray, P: np.ndarray, yaw: np.ndarray, on: np.ndarray) -> np.ndarray:
        """``p`` (2,) moved into the support polygon of the feet ``on`` (2,) bool (each sole less the ZMP
        margin; two soles: the box around both in their mean heading)."""
        hmax = self._half - self.gains_.zmp_margin
        feet = np.flatnonzero(on)
        if len(feet) == 1:
            f = feet[0]
            cs, sn = math.cos(yaw[f]), math.sin(yaw[f])
            rot = np.array([[cs, sn], [-sn, cs]])
            rel = np.clip(rot @ (p - P[f, :2]), -hmax[f], hmax[f])
            return P[f, :2] + rot.T @ rel
        mid = P[:, :2].mean(axis=0)
        a = math.atan2(math.sin(yaw[0]) + math.sin(yaw[1]), math.cos(yaw[0]) + math.cos(yaw[1]))
        cs, sn = math.cos(a), math.sin(a)
        rot = np.array([[cs, sn], [-sn, cs]])
        ends = (rot @ (P[:, :2] - mid).T).T  # (2, 2) sole centres in the mean frame
        h = hmax.max(axis=0)
        rel = np.clip(rot @ (p - mid), ends.min(axis=0) - h, ends.max(axis=0) + h)
        return mid + rot.T @ rel

    def _joints(self, i: int, w: np.ndarray) -> np.ndarray:
        """The landing offsets as (J,) joint offsets through each leg's Jacobian of the plan's posture, the
        pelvis following the forward offset of the feet that carry the weight (module doc, item 4)."""
        yaw = self._yaw[i]
        cs, sn = math.cos(yaw), math.sin(yaw)
        RpT = np.array([[cs, sn], [-sn, cs]])
        o_pel = _along(w @ self._off, yaw)
        out = np.zeros(len(self.plan.joint_names))
        for s in (0, 1):
            dpos = np.zeros(6)
            dpos[:2] = RpT @ (self._off[s] - o_pel)
            out[self._leg_cols[s]] = self._jinv[i, s] @ dpos
        return out

    def _damp(self, out: np.ndarray, w: np.ndarray, yaw_f: np.ndarray) -> None:
        """Ankle damping: each supporting ankle's roll and pitch take the gyro's rates about its foot's axes
        (the IMU's frame turned by the foot's heading against the torso's), times the gain and the foot's
        share of the support."""
        d, G = self._d, self.gains_
        gyro = d.sensordata[self._gyro:self._gyro + 3]
        Ri = d.site_xmat[self._imu].reshape(3, 3)
        rel = yaw_f - math.atan2(Ri[1, 0], Ri[0, 0])
        for s in (0, 1):
            if w[s] > 0:
                c, sn = math.cos(rel[s]), math.sin(rel[s])
                pitch, roll = self._leg_cols[s, self._ankle[s]]
                out[roll] += G.damping * w[s] * (c * gyro[0] + sn * gyro[1])
                out[pitch] += G.damping * w[s] * (-sn * gyro[0] + c * gyro[1])
