"""The planned motion's whole-body dynamics through Pinocchio: what the cart-table model of the preview
controller and the joint-position plan leave out.

- :meth:`PlanDynamics.zmp`: the ZMP of the planned motion itself, from the centroidal momentum of the whole
  body (COM c, angular momentum L about it): ``p = c - (c_z c'' -+ L'/m) / (c_z'' + g)``; the swing leg,
  the arms and the COM's height move it off the cart-table model's.
- :meth:`PlanDynamics.servo_offsets`: the position servos' deflection under the planned motion. Pinocchio's
  inverse dynamics (RNEA) of the plan, the floor's wrench shared by the feet that carry the weight (the
  plan's support weights: the weighted least-norm wrenches that balance the base), gives each joint's
  torque tau; a servo ``kp (q_cmd - q) - kv q'`` gives it at ``q_cmd = q + (tau + kv q') / kp`` (within its
  force limit).

Both work on the plan sampled every ``k`` control steps; time derivatives are finite differences, the plan
standing still before its start and after its end.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hoapexp.gait.body import Body
from hoapexp.gait.preview import GRAVITY
from hoapexp.robot.loader import LoadedRobot

_PAD = 4  # repeated end postures: the plan stands still there


class PlanDynamics:
    """Whole-body dynamics of a pattern generator's plans on ``robot`` (its Pinocchio model, the soles of
    ``body``'s legs and the MuJoCo servos' gains)."""

    def __init__(self, robot: LoadedRobot, body: Body):
        self.robot, self.body = robot, body
        pm = robot.pin_model.copy()
        self._soles = []
        for site, leg in zip(robot.spec.foot_sites, body.legs, strict=True):
            frame = pin.Frame(f"{site}_plan", pm.getJointId(leg.names[-1]), 0,
                              pin.SE3(leg.sole_rot, leg.sole), pin.FrameType.OP_FRAME)
            self._soles.append(pm.addFrame(frame))
        self.model, self.data = pm, pm.createData()
        self.mass = float(sum(pm.inertias[i].mass for i in range(pm.njoints)))
        m, names = robot.mj_model, robot.spec.joints
        act = [robot.mj_actuator_id[n] for n in names]
        self.kp = m.actuator_gainprm[act, 0].copy()
        self.kv = -m.actuator_biasprm[act, 2].copy()
        self.effort = m.actuator_forcerange[act, 1].copy()
        self._v = np.array([robot.pin_v_idx[n] for n in names])
        self._q = np.array([robot.pin_q_idx[n] for n in names])

    def states(self, q: np.ndarray, pelvis: np.ndarray, idx: np.ndarray, dt: float
               ) -> tuple[list, np.ndarray, np.ndarray]:
        """Pinocchio configurations, velocities and accelerations of the plan (joints q (N, J), pelvis
        (N, 4) x, y, z, yaw) at samples ``idx`` ``dt`` apart, padded by ``_PAD`` standing samples each end."""
        r = self.robot
        Q = np.tile(r.mj_to_pin(r.home_qpos(), np.zeros(r.mj_model.nv))[0], (len(idx), 1))
        Q[:, 0:3] = pelvis[idx, :3]
        half = 0.5 * pelvis[idx, 3]
        Q[:, 3:7] = np.column_stack([np.zeros((len(idx), 2)), np.sin(half), np.cos(half)])  # x y z w
        Q[:, self._q] = q[idx]
        qs = list(Q)
        qs = [qs[0]] * _PAD + qs + [qs[-1]] * _PAD
        v = np.array([pin.difference(self.model, a, b) / dt for a, b in zip(qs[:-1], qs[1:], strict=True)])
        v = np.vstack([v, v[-1:]])  # the last sample keeps the velocity before it
        return qs, v, np.gradient(v, dt, axis=0)

    def zmp(self, q: np.ndarray, pelvis: np.ndarray, idx: np.ndarray, dt: float) -> np.ndarray:
        """(len(idx), 2) ZMP of the planned motion (module doc)."""
        qs, v, _ = self.states(q, pelvis, idx, dt)
        pm, pd = self.model, self.data
        c, L = np.empty((len(qs), 3)), np.empty((len(qs), 3))
        for j, (qq, vv) in enumerate(zip(qs, v, strict=True)):
            h = pin.computeCentroidalMomentum(pm, pd, qq, vv)
            c[j], L[j] = pd.com[0], h.angular
        cdd = np.gradient(np.gradient(c, dt, axis=0), dt, axis=0)[_PAD:-_PAD]
        Ld = np.gradient(L, dt, axis=0)[_PAD:-_PAD] / self.mass
        c = c[_PAD:-_PAD]
        den = cdd[:, 2] + GRAVITY
        return np.column_stack([c[:, 0] - (c[:, 2] * cdd[:, 0] + Ld[:, 1]) / den,
                                c[:, 1] - (c[:, 2] * cdd[:, 1] - Ld[:, 0]) / den])

    def servo_offsets(self, q: np.ndarray, pelvis: np.ndarray, idx: np.ndarray, dt: float,
                      weights: np.ndarray) -> np.ndarray:
        """(len(idx), J) target offsets that make the servos hold the plan under its own dynamics
        (module doc); ``weights`` (len(idx), 2): each foot's share of the support."""
        qs, v, a = self.states(q, pelvis, idx, dt)
        pm, pd = self.model, self.data
        out = np.empty((len(idx), len(self._v)))
        for j in range(len(idx)):
            qq, vv, aa = qs[j + _PAD], v[j + _PAD], a[j + _PAD]
            tau = pin.rnea(pm, pd, qq, vv, aa).copy()
            pin.computeJointJacobians(pm, pd, qq)
            pin.updateFramePlacements(pm, pd)
            on = [s for s in (0, 1) if weights[j, s] > 1e-6]
            J = [pin.getFrameJacobian(pm, pd, self._soles[s], pin.LOCAL_WORLD_ALIGNED) for s in on]
            A = np.hstack([Js[:, :6].T for Js in J])  # the wrenches' action on the base
            w = np.repeat([weights[j, s] for s in on], 6)
            f = (w[:, None] * A.T) @ np.linalg.solve((A * w) @ A.T, tau[:6])
            for n, Js in enumerate(J):
                tau -= Js.T @ f[6 * n: 6 * n + 6]
            qdot = vv[self._v]
            out[j] = np.clip(tau[self._v] + self.kv * qdot, -self.effort, self.effort) / self.kp
        return out
