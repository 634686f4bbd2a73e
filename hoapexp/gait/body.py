"""A robot's body as the pattern generator sees it, read from the model rather than from a joint-name list:
its two legs, their inverse kinematics and size, and the arms' counter-swing joints.

**Legs.** Each leg is the chain of hinges from the pelvis down to a sole (the robot's ``foot_sites``),
found in Pinocchio's kinematic tree. Its six joints take their roles from their axes in the pelvis frame
(one about z: hip yaw; two about x: hip roll, then ankle roll; three about y: hip pitch, knee, ankle
pitch, in that order down the leg), whatever their order. The leg's inverse kinematics is the closed form
of :mod:`hoapexp.gait.ik` where the chain has its shape (hip yaw, pitch and roll about one point, thigh and
shank straight below, ankle roll at the ankle pitch); otherwise Newton's method on the chain, every sample
at once (:meth:`LegChain.ik`).

**Size.** ``leg_length`` is thigh plus shank (hip to knee to ankle pitch). :data:`REFERENCE_LEG` is the
leg the session's lengths are written for; :attr:`Body.scale` is the robot's leg over it, so that a step,
a swing height or a kick's reach given for the reference leg is as long relative to every robot's leg.

**Arms.** The robot config names, per side, the shoulder pitch, shoulder roll, upper-arm yaw and elbow
(``RobotSpec.arms``) and the sign of each joint that swings the arm forward, out, about its axis and
bends the elbow (``RobotSpec.arm_signs``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

from hoapexp.errors import DataError
from hoapexp.gait.ik import LegGeometry, leg_ik
from hoapexp.robot.loader import LoadedRobot

ROLES = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
#: the leg (thigh + shank, m) that the session's lengths are given for
REFERENCE_LEG = 0.2
_UNIT = {"RX": np.array([1.0, 0, 0]), "RY": np.array([0, 1.0, 0]), "RZ": np.array([0, 0, 1.0])}


def _axis(jm) -> np.ndarray:
    """The unit axis (3,) of a revolute Pinocchio joint model, in its own frame."""
    short = jm.shortname()
    for key, unit in _UNIT.items():
        if short.endswith(key):
            return unit
    ext = jm.extract()
    if hasattr(ext, "axis"):
        return np.asarray(ext.axis, float)
    raise DataError(short, "is not a hinge", "a leg of the pattern generator is a chain of hinges")


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations by ``angle`` (N,) about the unit ``axis`` (3,) (Rodrigues)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def _turn(R: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``R @ rotation(axis, angle)`` for (N, 3, 3) R: about a coordinate axis only two columns change."""
    k = np.flatnonzero(axis)
    if len(k) != 1:
        return R @ _axis_rotation(axis, angle)
    a = int(k[0])
    b, c = (a + 1) % 3, (a + 2) % 3
    s = np.sign(axis[a]) * np.sin(angle)[:, None]
    co = np.cos(angle)[:, None]
    out = np.array(R)
    out[:, :, b] = co * R[:, :, b] + s * R[:, :, c]
    out[:, :, c] = co * R[:, :, c] - s * R[:, :, b]
    return out


def _rotvec(R: np.ndarray) -> np.ndarray:
    """(N, 3) sin(angle) * axis of rotations (N, 3, 3): the rotation vector to first order, a descent
    direction for Newton's method on the orientation and zero exactly at the target."""
    return 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)


def _pose_error(pos: np.ndarray, rot: np.ndarray, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(N, 6) position and rotation error of sole poses (p, R) against targets (pos, rot)."""
    return np.concatenate([pos - p, _rotvec(rot @ np.transpose(R, (0, 2, 1)))], axis=1)


@dataclass(frozen=True)
class LegChain:
    """One leg from the pelvis to its sole: per joint (pelvis to foot) the name, placement in the parent
    (rotation ``rot`` (n, 3, 3), position ``pos`` (n, 3)), axis (n, 3) and range ``lo``/``hi`` (n,); the
    sole centre ``sole`` (3,) and orientation ``sole_rot`` (3, 3) in the last joint's frame; the joints'
    roles (role -> index) and the posture Newton's method starts from ``q0`` (n,)."""

    side: str
    names: tuple[str, ...]
    rot: np.ndarray
    pos: np.ndarray
    axis: np.ndarray
    sole: np.ndarray
    sole_rot: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    roles: dict
    q0: np.ndarray

    @cached_property
    def _straight(self) -> np.ndarray:
        """(n,) bool: the joint's placement does not rotate its frame."""
        return np.array([np.array_equal(r, np.eye(3)) for r in self.rot])

    @property
    def thigh(self) -> float:
        """Hip pitch to knee, m (the joints' origins)."""
        return float(np.linalg.norm(self.pos[self.roles["hip_pitch"] + 1: self.roles["knee"] + 1].sum(0)))

    @property
    def shank(self) -> float:
        """Knee to ankle pitch, m."""
        return float(np.linalg.norm(self.pos[self.roles["knee"] + 1: self.roles["ankle_pitch"] + 1].sum(0)))

    def frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For postures q (N, n): each joint's axis (N, n, 3) and origin (N, n, 3) in the pelvis frame, the
        sole's position (N, 3) and rotation (N, 3, 3)."""
        q = np.atleast_2d(np.asarray(q, float))
        N, n = q.shape
        R = np.broadcast_to(np.eye(3), (N, 3, 3))
        p = np.zeros((N, 3))
        axes, origins = np.empty((N, n, 3)), np.empty((N, n, 3))
        for j in range(n):
            p = p + R @ self.pos[j]
            if not self._straight[j]:
                R = R @ self.rot[j]
            axes[:, j], origins[:, j] = R @ self.axis[j], p
            R = _turn(R, self.axis[j], q[:, j])
        return axes, origins, p + R @ self.sole, R @ self.sole_rot

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sole positions (N, 3) and rotations (N, 3, 3) in the pelvis frame for postures q (N, n)."""
        _, _, p, R = self.frames(q)
        return p, R

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sole positions (N, 3), rotations (N, 3, 3) and the geometric Jacobian (N, 6, n) (linear rows
        first, then angular; pelvis frame)."""
        axes, origins, p, R = self.frames(q)
        J = np.concatenate([np.cross(axes, p[:, None] - origins), axes], axis=2).transpose(0, 2, 1)
        return p, R, J

    def ik(self, pos: np.ndarray, rot: np.ndarray, q_init: np.ndarray | None = None, tol: float = 1e-9,
           iterations: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (N, n) placing the sole at positions (N, 3) and rotations (N, 3, 3) in the pelvis
        frame: damped Newton steps from ``q_init`` (N, n) (default ``q0``) within the joints' ranges, every
        sample at once. Returns them and reachable (N,) bool: the sole within 1e-6 m and 1e-6 rad of its
        target."""
        pos = np.atleast_2d(np.asarray(pos, float))
        rot = np.asarray(rot, float).reshape(-1, 3, 3)
        N = len(pos)
        q = np.tile(self.q0, (N, 1)) if q_init is None else np.clip(np.array(q_init, float), self.lo, self.hi)
        active = np.ones(N, bool)
        err = np.full(N, np.inf)
        lam = 1e-8 * np.eye(len(self.names))
        for _ in range(iterations):
            idx = np.flatnonzero(active)
            if not len(idx):
                break
            p, R, J = self.jacobian(q[idx])
            e = _pose_error(pos[idx], rot[idx], p, R)
            err[idx] = np.abs(e).max(axis=1)
            Jt = np.transpose(J, (0, 2, 1))
            dq = np.linalg.solve(Jt @ J + lam, (Jt @ e[:, :, None]))[:, :, 0]
            q[idx] = np.clip(q[idx] + dq, self.lo, self.hi)
            active[idx] = err[idx] > tol
        if active.any():  # the last step's error
            idx = np.flatnonzero(active)
            err[idx] = np.abs(_pose_error(pos[idx], rot[idx], *self.fk(q[idx]))).max(axis=1)
        return q, err < 1e-6

    def closed_form(self) -> LegGeometry | None:
        """The leg's numbers for the closed-form IK when the chain has its shape (module doc), else None."""
        r, order = self.roles, ("hip_yaw", "hip_pitch", "hip_roll", "knee", "ankle_pitch", "ankle_roll")
        if tuple(sorted(r, key=r.get)) != order or len(self.names) != 6:
            return None
        if not (np.allclose(self.rot, np.eye(3), atol=0) and np.allclose(np.abs(self.axis).sum(1), 1, atol=0)
                and (self.axis.sum(1) > 0).all() and np.allclose(self.sole_rot, np.eye(3), atol=0)):
            return None
        zero = (1, 2, 5)
        if any(self.pos[j].any() for j in zero) or self.pos[3][:2].any() or self.pos[4][:2].any() \
                or self.sole[:2].any():
            return None
        hip = self.pos[0]
        return LegGeometry(hip_offset=(float(hip[0]), abs(float(hip[1])), float(hip[2])),
                           thigh=-float(self.pos[3][2]), shank=-float(self.pos[4][2]),
                           ankle_to_sole=-float(self.sole[2]))


def _chain(robot: LoadedRobot, site: str, side: str, home: np.ndarray) -> LegChain:
    """The chain of hinges from the base to the body carrying ``site`` (module doc)."""
    mj, pm = robot.mj_model, robot.pin_model
    body = mj.body(int(mj.site(site).bodyid[0])).name
    if not pm.existFrame(body):
        raise DataError(str(robot.spec.model_file), f"foot body '{body}' is not in the Pinocchio model")
    frame = pm.frames[pm.getFrameId(body)]
    jid, ids = frame.parentJoint, []
    while jid > 1:  # up to the free flyer
        ids.append(jid)
        jid = pm.parents[jid]
    ids.reverse()
    names = tuple(pm.names[j] for j in ids)
    rot = np.array([pm.jointPlacements[j].rotation for j in ids])
    pos = np.array([pm.jointPlacements[j].translation for j in ids])
    axis = np.array([_axis(pm.joints[j]) for j in ids])
    # the body's frame in its joint's frame, then the site in the body (MuJoCo)
    fR, fp = frame.placement.rotation, frame.placement.translation
    srot = np.zeros(9)
    mujoco.mju_quat2Mat(srot, mj.site_quat[mj.site(site).id])
    sole = fp + fR @ mj.site_pos[mj.site(site).id]
    sole_rot = fR @ srot.reshape(3, 3)
    lo = np.array([pm.lowerPositionLimit[pm.joints[j].idx_q] for j in ids])
    hi = np.array([pm.upperPositionLimit[pm.joints[j].idx_q] for j in ids])
    # the axes in the pelvis frame at the zero posture give the roles
    Rw = np.eye(3)
    world = []
    for j in range(len(ids)):
        Rw = Rw @ rot[j]
        world.append(Rw @ axis[j])
    dominant = [int(np.argmax(np.abs(a))) for a in world]
    by_axis = {k: [j for j, d in enumerate(dominant) if d == k] for k in range(3)}
    if len(ids) != 6 or [len(by_axis[k]) for k in range(3)] != [2, 3, 1]:
        raise DataError(str(robot.spec.model_file),
                        f"the {side} leg (pelvis to '{site}') has joints {', '.join(names)}",
                        "the pattern generator needs six hinges: hip yaw, roll and pitch, knee, ankle pitch "
                        "and roll")
    roles = {"hip_yaw": by_axis[2][0], "hip_roll": by_axis[0][0], "ankle_roll": by_axis[0][1],
             "hip_pitch": by_axis[1][0], "knee": by_axis[1][1], "ankle_pitch": by_axis[1][2]}
    q0 = np.clip(home[[robot.spec.joints.index(n) for n in names]], lo, hi)
    return LegChain(side=side, names=names, rot=rot, pos=pos, axis=axis, sole=sole, sole_rot=sole_rot,
                    lo=lo, hi=hi, roles=roles, q0=q0)


class Body:
    """The legs (left, right) of a loaded robot (:class:`LegChain`), their IK and size, and its arms."""

    def __init__(self, robot: LoadedRobot):
        self.robot = robot
        spec = robot.spec
        home = robot.joint_vector(robot.home_qpos())
        self.legs = tuple(_chain(robot, site, side, home)
                          for site, side in zip(spec.foot_sites, ("left", "right"), strict=True))
        geoms = [leg.closed_form() for leg in self.legs]
        #: the closed form's numbers (hoapexp.gait.ik) when both legs have its shape and mirror each other
        same = geoms[0] is not None and geoms[0] == geoms[1]
        self.geometry: LegGeometry | None = geoms[0] if same else None
        left = self.legs[0]
        self.leg_length = left.thigh + left.shank
        self.scale = self.leg_length / REFERENCE_LEG
        self.thigh = left.thigh

    def joint_names(self, side: int) -> tuple[str, ...]:
        """The leg's six joints, pelvis to foot (the columns of :meth:`ik`'s output)."""
        return self.legs[side].names

    def role(self, side: int, role: str) -> str:
        """The name of the leg joint with ``role`` (one of :data:`ROLES`) on ``side`` (0 left, 1 right)."""
        leg = self.legs[side]
        return leg.names[leg.roles[role]]

    def role_joints(self) -> dict[str, list[str]]:
        """Each leg role (:data:`ROLES`) -> its joint on the left and the right leg."""
        return {role: [self.role(side, role) for side in (0, 1)] for role in ROLES}

    def ik(self, side: int, pos: np.ndarray, rot: np.ndarray, q_init: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray]:
        """(N, 6) joint angles of leg ``side`` (:meth:`joint_names` order) for sole poses in the pelvis
        frame, and reachable (N,): the closed form where the legs have its shape, else Newton's method
        (from ``q_init`` (N, 6) where given)."""
        if self.geometry is not None:
            return leg_ik(pos, rot, self.legs[side].side, self.geometry)
        return self.legs[side].ik(pos, rot, q_init)

    def fk(self, side: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sole positions (N, 3) and rotations (N, 3, 3) in the pelvis frame for leg postures (N, 6)."""
        return self.legs[side].fk(q)

    def hip(self, side: int) -> np.ndarray:
        """(3,) where the sole of the straight leg is, in the pelvis frame, raised to the first joint's
        height: the hip the foot stands under."""
        if self.geometry is not None:
            return self.geometry.hip(self.legs[side].side)
        p, _ = self.fk(side, np.zeros((1, 6)))
        return np.array([p[0, 0], p[0, 1], self.legs[side].pos[0, 2]])

    def stance_height(self, knee_bend: float) -> float:
        """The pelvis height above the floor at which a sole flat below :meth:`hip` bends the knee by
        ``knee_bend`` rad."""
        if self.geometry is not None:
            g = self.geometry
            leg = math.sqrt(g.thigh**2 + g.shank**2 + 2 * g.thigh * g.shank * math.cos(knee_bend))
            return g.ankle_to_sole + leg - g.hip_offset[2]
        leg, k = self.legs[0], self.legs[0].roles["knee"]
        hip = self.hip(0)
        lo, hi = 0.0, -float(self.fk(0, np.zeros((1, 6)))[0][0, 2])
        for _ in range(60):  # bisection on the height: the knee bends more as the pelvis comes down
            h = 0.5 * (lo + hi)
            q, _ = leg.ik(np.array([[hip[0], hip[1], -h]]), np.eye(3)[None])
            if q[0, k] > knee_bend:
                lo = h
            else:
                hi = h
        return 0.5 * (lo + hi)


def sole_half_size(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """(2,) half the length and width of a foot's sole: the extent, in the foot's frame, of its body's box
    and sphere geoms (the ones that meet the floor)."""
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body_id:
            continue
        kind, size, pos = model.geom_type[g], model.geom_size[g], model.geom_pos[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            half = size[:2]
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            half = np.full(2, size[0])
        else:
            continue
        lo, hi = np.minimum(lo, pos[:2] - half), np.maximum(hi, pos[:2] + half)
    if not np.isfinite(lo).all():
        raise DataError(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body_id),
                        "has no box or sphere geom", "the sole's contacts are boxes or spheres")
    return 0.5 * (hi - lo)
