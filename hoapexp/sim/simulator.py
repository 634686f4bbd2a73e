"""MuJoCo execution of joint targets on a registered robot: step by step (for closed-loop control) or a whole
(N, 25) target sequence into a :class:`~hoapexp.data.recording.Recording`.

Each control step sets the 25 position-actuator targets and advances the physics by ``sim_dt``. The step
is split as MuJoCo allows (``mj_step2`` then ``mj_step1``) so that, at the same cost as ``mj_step``, the
returned joint angles, base pose and gyro belong to the new state; the accelerometer and foot forces come
from the acceleration stage and so describe the step just taken (one physics step, 1 ms, older).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError, require
from hoapexp.progress import progress_bar
from hoapexp.robot.loader import LoadedRobot, load_robot


@dataclass
class Observation:
    """One sensor reading: q (25,) canonical joint angles, gyro (3,) rad/s and acc (3,) m/s^2 in the IMU
    frame, base_pos (3,) and base_quat (4,) w x y z of the base body in the world, foot_force (2,) N
    (left, right), t simulated seconds."""

    t: float
    q: np.ndarray
    gyro: np.ndarray
    acc: np.ndarray
    base_pos: np.ndarray
    base_quat: np.ndarray
    foot_force: np.ndarray


class Simulator:
    """A robot in its MuJoCo scene, driven by position targets.

    Args:
        robot: registered robot name or a :class:`LoadedRobot`.
        sim_dt: physics time step (s); one control target per physics step. It is written into the
            robot's MjModel (shared with whoever passed a :class:`LoadedRobot`).
        fall_ratio: the robot counts as fallen once its base is lower than this fraction of the standing
            (home keyframe) base height.
    Attributes:
        fallen: True once a fall was detected since the last :meth:`reset`; fall_time: when (s), else None.
    """

    def __init__(self, robot: str | LoadedRobot = "hoap2", sim_dt: float = 1e-3, fall_ratio: float = 0.7):
        require(0 < sim_dt <= 0.01, "sim_dt", sim_dt, "in (0, 0.01] s")
        require(0 < fall_ratio < 1, "fall_ratio", fall_ratio, "in (0, 1)")
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        self.model = self.robot.mj_model
        self.model.opt.timestep = sim_dt
        self.data = mujoco.MjData(self.model)
        self.sim_dt, self.fall_ratio = sim_dt, fall_ratio
        spec, m = self.robot.spec, self.model
        self.joint_names = list(spec.joints)
        self._qadr = np.array([self.robot.mj_qpos_adr[n] for n in spec.joints])
        self._act = np.array([self.robot.mj_actuator_id[n] for n in spec.joints])
        self._ctrl_lo = m.actuator_ctrlrange[self._act, 0]
        self._ctrl_hi = m.actuator_ctrlrange[self._act, 1]

        def sens(name: str) -> slice:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if sid < 0:
                raise DataError(str(spec.model_file), f"sensor '{name}' missing")
            a = int(m.sensor_adr[sid])
            return slice(a, a + int(m.sensor_dim[sid]))

        self._gyro, self._acc = sens(spec.gyro_sensor), sens(spec.acc_sensor)
        self._touch = [sens(s).start for s in spec.foot_touch_sensors]
        jid = int(m.body_jntadr[self.robot.base_body_id])
        self._root = int(m.jnt_qposadr[jid])
        self._home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, spec.home_key)
        self.stand_height = float(self.robot.home_qpos()[self._root + 2])
        self.fallen, self.fall_time = False, None

    # ------------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        return float(self.data.time)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised since the last reset (name -> count); empty for a clean run."""
        return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(self.data.warning) if w.number}

    def reset(self) -> Observation:
        """Back to the home keyframe at t = 0 (position targets = the home pose)."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        mujoco.mj_forward(self.model, self.data)
        self.fallen, self.fall_time = False, None
        return self.observe()

    def observe(self) -> Observation:
        d, r = self.data, self._root
        s = d.sensordata
        return Observation(
            t=float(d.time),
            q=d.qpos[self._qadr].copy(),
            gyro=s[self._gyro].copy(),
            acc=s[self._acc].copy(),
            base_pos=d.qpos[r : r + 3].copy(),
            base_quat=d.qpos[r + 3 : r + 7].copy(),
            foot_force=np.array([s[self._touch[0]], s[self._touch[1]]]),
        )

    def _advance(self, q_cmd: np.ndarray) -> None:
        d = self.data
        d.ctrl[self._act] = q_cmd
        mujoco.mj_step2(self.model, d)
        mujoco.mj_step1(self.model, d)
        if not self.fallen and d.qpos[self._root + 2] < self.fall_ratio * self.stand_height:
            self.fallen, self.fall_time = True, float(d.time)

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Apply (25,) canonical-order position targets for one physics step; the new observation."""
        q_cmd = np.asarray(q_cmd, float)
        if q_cmd.shape != (len(self.joint_names),):
            raise DataError("q_cmd", f"expected shape ({len(self.joint_names)},), got {q_cmd.shape}")
        self._advance(q_cmd)
        return self.observe()

    # ------------------------------------------------------------------ whole sequences
    def run(
        self,
        q_cmd: np.ndarray,
        labels: np.ndarray | None = None,
        label_names: list[str] | None = None,
        record_every: int = 10,
        progress: bool = True,
        reset: bool = True,
        source: str = "simulation",
        feedback=None,
    ) -> Recording:
        """Execute (N, 25) targets (one per physics step) and record every ``record_every``-th state.

        Sample i of the recording is the state at time ``i * record_every * sim_dt`` with the target applied
        from then on (``q_cmd[i * record_every]``, plus the feedback's offsets) and its label. A fall does
        not stop the run: it sets :attr:`fallen` and :attr:`fall_time`.

        ``feedback``: a closed-loop correction of the targets (:class:`hoapexp.gait.balance.BalanceFeedback`):
        ``feedback.start(sim)`` after the reset, then every ``feedback.every`` steps ``feedback.update(k)``
        gives (25,) offsets added to the targets from step k on (within the actuators' ranges); the
        recording's ``q_cmd`` then holds the targets sent.
        """
        q_cmd = self._checked_targets(q_cmd, labels, record_every)
        J = len(self.joint_names)
        if reset:
            self.reset()
        N = len(q_cmd)
        idx = np.arange(0, N, record_every)
        T = len(idx)
        q = np.empty((T, J))
        gyro, acc, pos = np.empty((T, 3)), np.empty((T, 3)), np.empty((T, 3))
        quat, force = np.empty((T, 4)), np.empty((T, 2))
        d, r, s = self.data, self._root, self.data.sensordata
        sent = q_cmd[idx].copy()
        if feedback is not None:
            feedback.start(self)
        every = int(feedback.every) if feedback is not None else 0
        lo, hi = self._ctrl_lo, self._ctrl_hi
        i = 0
        for k in progress_bar(range(N), progress=progress, desc="simulating", unit="step", mininterval=1.0):
            if every and k % every == 0:
                off = feedback.update(k)
            cmd = q_cmd[k] if not every else np.minimum(np.maximum(q_cmd[k] + off, lo), hi)
            if k % record_every == 0:
                sent[i] = cmd
                q[i] = d.qpos[self._qadr]
                gyro[i] = s[self._gyro]
                acc[i] = s[self._acc]
                pos[i] = d.qpos[r : r + 3]
                quat[i] = d.qpos[r + 3 : r + 7]
                force[i] = (s[self._touch[0]], s[self._touch[1]])
                i += 1
            self._advance(cmd)
        dt = record_every * self.sim_dt
        return Recording(
            t=np.arange(T) * dt,
            q=q,
            joint_names=list(self.joint_names),
            dt=dt,
            q_cmd=sent,
            gyro=gyro,
            acc=acc,
            base_pos=pos,
            base_quat=quat,
            foot_force=force,
            labels=None if labels is None else np.asarray(labels, np.int64)[idx].copy(),
            label_names=None if label_names is None else list(label_names),
            source=source,
        )

    def _checked_targets(self, q_cmd: np.ndarray, labels: np.ndarray | None, record_every: int) -> np.ndarray:
        """``q_cmd`` as an (N, 25) float array of finite targets; raise for it, ``labels`` or ``record_every``
        out of shape."""
        q_cmd = np.asarray(q_cmd, float)
        J = len(self.joint_names)
        if q_cmd.ndim != 2 or q_cmd.shape[1] != J or len(q_cmd) < 1:
            raise DataError("q_cmd", f"expected shape (N, {J}) with N >= 1, got {q_cmd.shape}")
        if not np.isfinite(q_cmd).all():
            raise DataError("q_cmd", "contains NaN or infinite targets")
        if not (isinstance(record_every, int | np.integer) and record_every >= 1):
            raise ConfigError("record_every", record_every, "an integer >= 1")
        if labels is not None and np.asarray(labels).shape != (len(q_cmd),):
            raise DataError("labels", f"expected shape ({len(q_cmd)},), got {np.asarray(labels).shape}")
        return q_cmd

    def foot_positions(self, rec: Recording) -> np.ndarray:
        """(T, 2, 3) world positions of the left and right sole sites for every sample of ``rec``
        (forward kinematics of its base pose and joint angles)."""
        m, d = self.model, mujoco.MjData(self.model)
        sites = [m.site(n).id for n in self.robot.spec.foot_sites]
        out = np.empty((rec.n_samples, 2, 3))
        qpos = self.robot.home_qpos()
        r = self._root
        for i in range(rec.n_samples):
            qpos[r : r + 3] = rec.base_pos[i]
            qpos[r + 3 : r + 7] = rec.base_quat[i]
            qpos[self._qadr] = rec.q[i]
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
            out[i] = d.site_xpos[sites]
        return out
