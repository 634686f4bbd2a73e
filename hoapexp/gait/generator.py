"""The walking pattern generator: behaviours -> footstep plan -> ZMP preview COM -> swing feet -> leg IK ->
joint targets (N, J) at the control rate (J: the robot's joints), with a behaviour label per sample.

Every behaviour starts and ends standing on both feet with the ZMP in the middle (the transition between
behaviours); the first one starts with a blend from the model's ``home`` keyframe. The pelvis is kept
upright at a constant height chosen so the stance knee is bent ``knee_bend`` radians (clear of the
straight-knee singularity), its heading is the mean of the feet's, and its horizontal position is corrected
so that the whole-body COM of the planned posture (MuJoCo kinematics, arms and swing leg included) follows
the preview-control COM. The targets are clipped to the joint ranges and rate-limited to the robot's speed
(MuJoCo's position actuators do not enforce it).

The robot comes in through :class:`hoapexp.gait.body.Body`: the legs and their IK found from the feet in the
model, the arms from the robot spec, and the session's lengths (steps, swing height, kick) given for a
0.2 m leg and scaled to the robot's.

With ``whole_body`` the plan is corrected by its whole-body dynamics (:mod:`hoapexp.gait.dynamics`,
Pinocchio): the ZMP of the planned motion itself (swing leg, arms, the COM's height) is compared with the
reference and a second preview controller on the difference moves the COM reference (Kajita et al., ICRA
2003, the second preview stage), until the difference is within a tenth of the sole's half-size or a
correction no longer halves it (at most ``zmp_passes`` times); then each target is offset by its servo's
deflection under the plan's joint torques.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from hoapexp.errors import ConfigError, require
from hoapexp.gait.body import Body, sole_half_size
from hoapexp.gait.dynamics import PlanDynamics
from hoapexp.gait.footsteps import STEP_BEHAVIOURS, Phase, StepParams, phase_boundaries, step_phases, support
from hoapexp.gait.ik import rot_z
from hoapexp.gait.kick import KickParams, kick_arm_signal, kick_phases, kick_swing
from hoapexp.gait.preview import preview_com
from hoapexp.gait.swing import min_jerk, step_swing
from hoapexp.robot.loader import LoadedRobot, load_robot

log = logging.getLogger(__name__)

BEHAVIOURS = (*STEP_BEHAVIOURS, "kick")
#: the whole-body correction stops once the plan's multibody ZMP is within this fraction of the sole's
#: smaller half-size of the reference everywhere (or once a correction no longer halves the error; beyond
#: two and a half times it, a warning)
ZMP_TOLERANCE = 0.1


@dataclass
class GaitTrajectory:
    """Output of :meth:`GaitGenerator.generate` (N samples every ``dt`` seconds).

    q_cmd (N, J) joint targets in canonical order; labels (N,) index into ``label_names``;
    zmp_ref (N, 2), com (N, 2) planned COM; feet (N, 2, 4) sole (x, y, z, yaw) of the left and right
    foot; pelvis (N, 4) (x, y, z, yaw) of the base; joint_names the canonical names; q_plan (N, J) the
    planned targets before the rate limit (q_cmd is them rate-limited to the joint speed).
    """

    q_cmd: np.ndarray
    labels: np.ndarray
    label_names: list[str]
    joint_names: list[str]
    dt: float
    zmp_ref: np.ndarray
    com: np.ndarray
    feet: np.ndarray
    pelvis: np.ndarray
    phases: list[Phase] = field(repr=False, default_factory=list)
    q_plan: np.ndarray | None = field(repr=False, default=None)

    @property
    def n_samples(self) -> int:
        return int(self.q_cmd.shape[0])


@dataclass(frozen=True)
class ArmSwing:
    """Amplitudes (rad) of the arms' counter-swing: shoulder pitch, shoulder roll (out), arm yaw, elbow."""

    pitch: float = 0.3
    roll: float = 0.1
    yaw: float = 0.15
    elbow: float = 0.3


class GaitGenerator:
    """Joint targets for a sequence of behaviours on a registered robot (its legs read from its model)."""

    def __init__(
        self,
        robot: str | LoadedRobot = "hoap2",
        step: StepParams | None = None,
        kick: KickParams | None = None,
        arms: ArmSwing | None = None,
        lift: float = 0.025,
        knee_bend: float = 1.0,
        settle: float = 1.0,
        control_dt: float = 1e-3,
        preview_dt: float = 0.005,
        preview_time: float = 1.6,
        com_iterations: int = 2,
        whole_body: bool = False,
        zmp_passes: int = 4,
    ):
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        self.step = (step or StepParams()).validate()
        self.kick = (kick or KickParams()).validate()
        self.arms = arms or ArmSwing()
        require(lift >= 0.02, "lift", lift, ">= 0.02 m (lower swing heights scuff the toes)")
        require(0.3 <= knee_bend <= 1.6, "knee_bend", knee_bend, "in [0.3, 1.6] rad")
        require(settle > 0, "settle", settle, "> 0 s")
        require(0 < control_dt <= 0.01, "control_dt", control_dt, "in (0, 0.01] s")
        require(preview_dt >= control_dt, "preview_dt", preview_dt, f">= control_dt ({control_dt})")
        require(com_iterations >= 0, "com_iterations", com_iterations, ">= 0")
        self.lift, self.knee_bend, self.settle = lift, knee_bend, settle
        self.control_dt, self.preview_dt, self.preview_time = control_dt, preview_dt, preview_time
        self.com_iterations = com_iterations
        require(isinstance(zmp_passes, int) and zmp_passes >= 0, "zmp_passes", zmp_passes, "an integer >= 0")
        require(isinstance(whole_body, bool), "whole_body", whole_body, "true or false")
        self.whole_body, self.zmp_passes = whole_body, zmp_passes
        m = self.robot.mj_model
        self.sole_half = np.array([sole_half_size(m, int(m.site_bodyid[m.site(s).id]))
                                    for s in self.robot.spec.foot_sites])
        self.body = Body(self.robot)
        b = self.body
        #: the plan's whole-body dynamics (Pinocchio), with ``whole_body`` only
        self.dynamics = PlanDynamics(self.robot, b) if whole_body else None
        # the session's lengths are for the reference leg: scaled to this robot's legs; the stance width is
        # the robot's hips
        self.step = replace(self.step, scale=b.scale, half_width=float(b.hip(0)[1]))
        self.kick = replace(self.kick, scale=b.scale)
        self.lift_m = lift * b.scale
        self.joint_names = list(self.robot.spec.joints)
        self._col = {n: i for i, n in enumerate(self.joint_names)}
        self._leg_cols = [np.array([self._col[n] for n in b.joint_names(s)]) for s in (0, 1)]
        self._data = mujoco.MjData(m)
        self.q_home = self.robot.joint_vector(self.robot.home_qpos())
        lo, hi = [], []
        for n in self.joint_names:
            jid = m.joint(n).id
            lo.append(m.jnt_range[jid, 0])
            hi.append(m.jnt_range[jid, 1])
        self._lo, self._hi = np.array(lo), np.array(hi)
        self.pelvis_height = b.stance_height(knee_bend)
        # home sole poses on the floor: where the plan starts
        d = self._data
        d.qpos[:] = self.robot.home_qpos()
        mujoco.mj_kinematics(m, d)
        self.feet_home = np.array([[*d.site(s).xpos[:2], 0.0] for s in self.robot.spec.foot_sites])

    # ------------------------------------------------------------------ plan
    def plan(self, behaviours: list[str], steps_per_behaviour: int) -> list[Phase]:
        """Support phases of the whole sequence, starting with a stand for the blend from home."""
        if not behaviours:
            raise ConfigError("behaviours", behaviours, "a non-empty list of " + ", ".join(BEHAVIOURS))
        for b in behaviours:
            if b not in BEHAVIOURS:
                raise ConfigError("behaviours", b, "one of " + ", ".join(BEHAVIOURS))
        require(
            isinstance(steps_per_behaviour, int) and steps_per_behaviour >= 1,
            "steps_per_behaviour",
            steps_per_behaviour,
            "an integer >= 1",
        )
        feet = self.feet_home.copy()
        mid = feet[:, :2].mean(axis=0)
        phases = [Phase("double", self.settle + 0.5, behaviours[0], feet, feet, mid, mid)]
        for b in behaviours:
            if b == "kick":
                new = kick_phases(feet, self.kick, label=b)
            else:
                new = step_phases(b, steps_per_behaviour, feet, self.step, label=b, lift=self.lift_m)
            phases += new
            feet = new[-1].feet1
        return phases

    # ------------------------------------------------------------------ sampling
    def _sample(self, phases: list[Phase]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """feet (N, 2, 4), arm signal (N,), zmp (N, 2), label names per sample (N,) object."""
        b = phase_boundaries(phases, self.control_dt)
        N = int(b[-1])
        feet = np.zeros((N, 2, 4))
        arm = np.zeros(N)
        zmp = np.zeros((N, 2))
        labels = np.empty(N, dtype=object)
        for ph, a, e in zip(phases, b[:-1], b[1:], strict=True):
            n = e - a
            s = np.arange(n) / max(n, 1)
            for side in (0, 1):
                feet[a:e, side, [0, 1, 3]] = ph.feet0[side]
            if ph.kind == "single":
                if ph.motion == "kick":
                    kp = ph.params["kick"]
                    feet[a:e, ph.swing] = kick_swing(ph.feet0[ph.swing], s, kp)
                    arm[a:e] = kick_arm_signal(s, kp)
                else:
                    feet[a:e, ph.swing] = step_swing(
                        ph.feet0[ph.swing], ph.feet1[ph.swing], s, lift=ph.params.get("lift", self.lift_m)
                    )
                    arm[a:e] = ph.arm0 + min_jerk(s) * (ph.arm1 - ph.arm0)
            else:
                arm[a:e] = ph.arm0
            zmp[a:e] = ph.zmp0 + s[:, None] * (ph.zmp1 - ph.zmp0)
            labels[a:e] = ph.label
        # unwrap the feet headings so that the pelvis heading is continuous over several turns
        feet[:, :, 3] = np.unwrap(feet[:, :, 3], axis=0)
        return feet, arm, zmp, labels

    def _com_plan(self, zmp: np.ndarray, zc: float) -> np.ndarray:
        """(N, 2) COM from ZMP preview control run every ``preview_dt`` and Hermite-interpolated."""
        k = max(1, int(round(self.preview_dt / self.control_dt)))
        coarse = zmp[::k]
        com, _ = preview_com(coarse, k * self.control_dt, zc, self.preview_time)
        tc = np.arange(len(coarse)) * k * self.control_dt
        t = np.arange(len(zmp)) * self.control_dt
        if len(tc) < 2:
            return np.repeat(com[:1, :, 0], len(zmp), axis=0)
        spline = CubicHermiteSpline(tc, com[:, :, 0], com[:, :, 1], axis=0)
        return spline(np.clip(t, 0, tc[-1]))

    def _arm_joints(self, q: np.ndarray, a: np.ndarray) -> None:
        """Write the arm joints of q (N, J) from the arm signal a (N,): each arm swings against its leg
        (``RobotSpec.arms``: shoulder pitch, roll, arm yaw and elbow per side, with the signs that swing the
        arm forward, out, about its axis and bend the elbow)."""
        c, h, A = self._col, self.q_home, self.arms
        spec = self.robot.spec
        for side, (joints, signs) in enumerate(zip(spec.arms, spec.arm_signs, strict=True)):
            fwd = -a if side == 0 else a  # +a: left foot ahead -> left arm back, right arm forward
            pitch, roll, yaw, elbow = (c[j] for j in joints)
            s_fwd, s_out, s_yaw, s_bend = signs
            q[:, pitch] = h[pitch] + s_fwd * (A.pitch * fwd)
            q[:, roll] = h[roll] + s_out * (A.roll * a * a)  # both arms out as they swing
            q[:, yaw] = h[yaw] + s_yaw * (A.yaw * a)
            q[:, elbow] = h[elbow] + s_bend * (A.elbow * (1 + fwd) / 2)  # the forward arm bends more

    def _legs(self, q: np.ndarray, pelvis: np.ndarray, feet: np.ndarray, warn: bool = True) -> None:
        """Write the leg joints of q (N, J) by IK of each sole relative to the pelvis (N, 4) (``warn``: log
        the targets out of reach)."""
        Rp_T = rot_z(-pelvis[:, 3])
        for side, name in ((0, "left"), (1, "right")):
            rel = np.einsum("nij,nj->ni", Rp_T, feet[:, side, :3] - pelvis[:, :3])
            R_rel = rot_z(feet[:, side, 3] - pelvis[:, 3])
            qleg, ok = self.body.ik(side, rel, R_rel, q[:, self._leg_cols[side]])
            if warn and not ok.all():  # the knee was clamped: the foot misses its target there
                log.warning(
                    "%s leg: %d of %d targets out of reach (knee clamped)", name, int((~ok).sum()), len(ok)
                )
            q[:, self._leg_cols[side]] = qleg

    def _com_of(self, q: np.ndarray, pelvis: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """(len(idx), 3) whole-body COM (MuJoCo kinematics) of postures q[idx] with pelvis poses."""
        m, d, r = self.robot.mj_model, self._data, self.robot
        out = np.empty((len(idx), 3))
        qpos = r.home_qpos()
        bid = r.base_body_id
        for i, k in enumerate(idx):
            qpos[0:3] = pelvis[k, :3]
            yaw = pelvis[k, 3]
            qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            r.set_joints(qpos, q[k])
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            out[i] = d.subtree_com[bid]
        return out

    def _fit_pelvis(self, q: np.ndarray, pelvis: np.ndarray, feet: np.ndarray, com: np.ndarray,
                    every: int = 10, warn: bool = True) -> None:
        """Move the pelvis (N, 4) so that the whole-body COM of the planned posture follows ``com`` (N, 2)
        (``com_iterations`` corrections, the COM measured every ``every`` samples), writing the legs' joints
        of q (N, J) in place (``warn``: log the targets out of reach after the last)."""
        N = len(q)
        idx = np.unique(np.r_[np.arange(0, N, every), N - 1])
        for it in range(self.com_iterations + 1):
            self._legs(q, pelvis, feet, warn and it == self.com_iterations)
            if it == self.com_iterations:
                break
            err = com[idx] - self._com_of(q, pelvis, idx)[:, :2]
            pelvis[:, 0] += np.interp(np.arange(N), idx, err[:, 0])
            pelvis[:, 1] += np.interp(np.arange(N), idx, err[:, 1])

    def _whole_body(self, q: np.ndarray, pelvis: np.ndarray, feet: np.ndarray, com: np.ndarray,
                    zmp: np.ndarray, zc: float, phases: list[Phase]) -> tuple[np.ndarray, np.ndarray]:
        """The plan corrected by its whole-body dynamics (module doc), on the plan sampled every k steps (the
        preview controller's rate), the pelvis then interpolated to the full rate: the corrected COM
        reference (N, 2) and the targets (N, J) with the servos' offsets; fits ``pelvis`` and the legs of
        ``q`` in place."""
        N = len(q)
        tol = ZMP_TOLERANCE * float(self.sole_half.min())
        k = max(1, int(round(self.preview_dt / self.control_dt)))
        # the first and the last phase stand still (the blend from home, the last pause): the corrections
        # settle there
        b = phase_boundaries(phases, self.control_dt)
        idx = np.arange(0, N, k)
        inner = ((idx >= b[1]) & (idx < b[-2]))[:, None]
        qc, pc = q[idx].copy(), pelvis[idx].copy()
        self._fit_pelvis(qc, pc, feet[idx], com[idx], every=2, warn=False)
        prev = np.inf
        for it in range(self.zmp_passes + 1):
            err = np.where(inner, self.dynamics.zmp(qc, pc, np.arange(len(idx)), k * self.control_dt)
                           - zmp[idx], 0.0)
            self.zmp_error_ = float(np.abs(err).max())
            # done once within tolerance, or once a correction no longer halves the error
            if self.zmp_error_ <= tol or self.zmp_error_ > 0.5 * prev or it == self.zmp_passes:
                break
            prev = self.zmp_error_
            dcom, _ = preview_com(-err, k * self.control_dt, zc, self.preview_time)
            com = com + np.column_stack([np.interp(np.arange(N), idx, dcom[:, a, 0]) for a in range(2)])
            self._fit_pelvis(qc, pc, feet[idx], com[idx], every=2, warn=False)
        log.log(logging.WARNING if self.zmp_error_ > 2.5 * tol else logging.INFO,
                "the plan's multibody ZMP is within %.1f mm of its reference after %d corrections",
                1e3 * self.zmp_error_, it)
        t = np.arange(N)
        legs = np.concatenate(self._leg_cols)
        for a in range(2):
            pelvis[:, a] = np.interp(t, idx, pc[:, a])
        for j in legs:  # Newton's start: the coarse plan's legs
            q[:, j] = np.interp(t, idx, qc[:, j])
        self._legs(q, pelvis, feet)
        # the servos' deflection under the plan's own dynamics, every 10 ms
        idx = np.arange(0, N, 2 * k)
        w = support(phases, self.control_dt, idx, zmp[idx], feet[idx][:, :, [0, 1, 3]])["w"]
        off = self.dynamics.servo_offsets(q, pelvis, idx, 2 * k * self.control_dt, w)
        self.servo_offset_ = float(np.abs(off[:, legs]).max())  # rad, the largest on a leg
        return com, q + np.column_stack([np.interp(t, idx, off[:, j]) for j in range(q.shape[1])])

    def com_height(self) -> float:
        """Height of the whole-body COM in the nominal stance (feet under the hips, arms at rest), m."""
        q = self.q_home.copy()[None]
        pelvis = np.array([[0.0, 0.0, self.pelvis_height, 0.0]])
        feet = np.zeros((1, 2, 4))
        for side in (0, 1):
            feet[0, side, :2] = self.body.hip(side)[:2]
        self._legs(q, pelvis, feet)
        self._arm_joints(q, np.zeros(1))
        return float(self._com_of(q, pelvis, np.array([0]))[0, 2])

    # ------------------------------------------------------------------ main entry
    def generate(self, behaviours: list[str], steps_per_behaviour: int) -> GaitTrajectory:
        """Joint targets for the behaviours in order, each ``steps_per_behaviour`` steps long."""
        phases = self.plan(behaviours, steps_per_behaviour)
        feet, arm, zmp, label_obj = self._sample(phases)
        N = len(zmp)
        zc = self.com_height()
        com = self._com_plan(zmp, zc)
        pelvis = np.zeros((N, 4))
        pelvis[:, 3] = feet[:, :, 3].mean(axis=1)
        pelvis[:, 2] = self.pelvis_height
        q = np.tile(self.q_home, (N, 1))
        self._arm_joints(q, arm)
        # first guess: the COM a fixed offset ahead of the pelvis; then correct by measured whole-body COM
        pelvis[:, :2] = com
        self.zmp_error_ = self.servo_offset_ = None
        if self.whole_body:
            com, q = self._whole_body(q, pelvis, feet, com, zmp, zc, phases)
        else:
            self._fit_pelvis(q, pelvis, feet, com)
        # blend from the home pose during the first `settle` seconds (the plan stands still there)
        n_blend = int(round(self.settle / self.control_dt))
        w = min_jerk(np.arange(n_blend) / n_blend)[:, None]
        q[:n_blend] = self.q_home + w * (q[:n_blend] - self.q_home)
        q_plan = np.clip(q, self._lo, self._hi)
        q = self._limit(q)
        names: list[str] = []
        for lab in label_obj:
            if lab not in names:
                names.append(lab)
        lab_idx = {n: i for i, n in enumerate(names)}
        labels = np.array([lab_idx[s] for s in label_obj], dtype=np.int64)
        return GaitTrajectory(
            q_cmd=q,
            labels=labels,
            label_names=names,
            joint_names=self.joint_names,
            dt=self.control_dt,
            zmp_ref=zmp,
            com=com,
            feet=feet,
            pelvis=pelvis,
            phases=phases,
            q_plan=q_plan,
        )

    def _limit(self, q: np.ndarray) -> np.ndarray:
        """Clip to the joint ranges, then rate-limit to the robot's joint speed."""
        q = np.clip(q, self._lo, self._hi)
        vmax = self.robot.spec.max_joint_speed * self.control_dt
        out = np.empty_like(q)
        out[0] = q[0]
        prev = q[0]
        for k in range(1, len(q)):
            prev = prev + np.clip(q[k] - prev, -vmax, vmax)
            out[k] = prev
        return out
