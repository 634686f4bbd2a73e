"""Running a phase (or latent) controller on the robot in MuJoCo, and saving what it did.

Timing: one control step every ``control_dt`` (the recording rate, 100 Hz); the physics runs at the
simulator's 1 kHz. Within a control step the target moves linearly from the previous command to the new one
(no 10 ms staircase), and every physics step is rate-limited to the robot's joint speed (5 rad/s), as the
gait generator's targets are. The run starts at ``home`` and blends smoothly (raised cosine) into the first
posture over ``blend_s`` before the phase starts to move, so the robot does not fall at t = 0. A replay
with a recorded setting-off (``ActionReplay.lead_in``, :func:`hoapexp.regen.replay.action.recorded_start`)
blends into its first command instead and plays it before the phase takes over; the blend and the
setting-off are not part of the walk (``walking`` False).

Control step k (after the blend): the gyro reading g_k (the state at the step's start) and the history
go to the policy, which returns theta_k (and z_k for a latent policy); the targets follow for 10 ms; the
reading at the next step is g_{k+1}, the one F predicts. Sample k of the saved run is the state at the
start of control step k with the command sent during it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.io import save_npz
from hoapexp.regen.model.sensors import check_sensors, observation_state, yaw_from_quat
from hoapexp.regen.replay.action import ActionReplay
from hoapexp.sim.simulator import Simulator

#: arrays saved beside the Recording's keys in runs/*.npz
EXTRA_KEYS = ("qpos", "qvel", "theta", "z", "walking", "solve_time_s", "fallback", "nlp_success")
#: saved where present (runs written before it lack it)
OPTIONAL_KEYS = ("angmom",)


@dataclass
class Run:
    """One executed run: the Recording (contract keys) and its per-control-step extras.

    extras: qpos (T, nq), qvel (T, nv) MuJoCo states; theta (T,) phase sent; z (T, 3) latent point sent;
    angmom (T, 3) MuJoCo's subtree angular momentum of the base body (kg m^2/s, world axes) at those states;
    walking (T,) bool, False during the blend; solve_time_s (T,) NaN where no optimiser ran; fallback (T,)
    bool, the NLP failed and the grid's answer was used; nlp_success (T,) bool; status: list of solver
    statuses; fell, fall_time.
    """

    name: str
    recording: Recording
    extras: dict = field(default_factory=dict)

    def save(self, path: str | os.PathLike) -> Path:
        arrays = self.recording.to_arrays()
        arrays.update({k: np.asarray(self.extras[k]) for k in EXTRA_KEYS})
        arrays.update({k: np.asarray(self.extras[k]) for k in OPTIONAL_KEYS if k in self.extras})
        arrays["status"] = np.asarray(self.extras.get("status", []), dtype=str)
        arrays["fell"] = np.asarray(bool(self.extras.get("fell", False)))
        arrays["fall_time"] = np.asarray(
            np.nan if self.extras.get("fall_time") is None else float(self.extras["fall_time"])
        )
        return save_npz(path, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Run:
        rec = Recording.load(path)
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in EXTRA_KEYS if k not in z.files]
            if missing:
                raise DataError(str(path), f"not a regeneration run (missing {', '.join(missing)})")
            ex = {k: z[k] for k in (*EXTRA_KEYS, *OPTIONAL_KEYS) if k in z.files}
            ex["status"] = [str(s) for s in z["status"]]
            ex["fell"] = bool(z["fell"])
            ft = float(z["fall_time"])
            ex["fall_time"] = None if np.isnan(ft) else ft
        return cls(Path(path).stem, rec, ex)


class Policy:
    """What picks each control step's phase. ``reset(theta0)`` once, then ``command(state_hist, k)``:
    state_hist (order, ns) sensory states, newest first -> (theta_k, z_k or None, info dict). The state's
    channels are the policy's ``sensors`` (:mod:`hoapexp.regen.model.sensors`; the gyro alone, ns = 3, unless
    the policy's F senses more)."""

    order: int = 2
    sensors: tuple[str, ...] = ("gyro",)

    def reset(self, theta0: float) -> None:
        raise NotImplementedError

    def command(self, state_hist: np.ndarray, k: int) -> tuple[float, np.ndarray | None, dict]:
        raise NotImplementedError


def substep_targets(
    prev_cmd: np.ndarray, cmd: np.ndarray, applied: np.ndarray, n_sub: int, vmax: float
) -> np.ndarray:
    """(n_sub, J) position targets of one control step's physics steps: the command ramped linearly from
    ``prev_cmd`` to ``cmd``, each target moving at most ``vmax`` (rad per physics step) from the one the
    actuators hold (``applied``, then the previous row)."""
    out = np.empty((n_sub, len(cmd)))
    for j in range(n_sub):
        target = prev_cmd + (cmd - prev_cmd) * (j + 1) / n_sub
        applied = applied + np.clip(target - applied, -vmax, vmax)
        out[j] = applied
    return out


class _Recorder:
    """What a run records at each control step: the state at the step's start and the command sent during
    it (the Recording's keys and the run's extras)."""

    REC = ("q", "q_cmd", "gyro", "acc", "base_pos", "base_quat", "foot_force")

    def __init__(self):
        self.rec = {k: [] for k in self.REC}
        self.ex = {k: [] for k in (*EXTRA_KEYS, *OPTIONAL_KEYS)}
        self.status: list[str] = []
        self.turned = False

    def add(self, obs, d, cmd, angmom, theta, z, walking: bool, info: dict) -> None:
        for k, v in (("q", obs.q), ("q_cmd", cmd), ("gyro", obs.gyro), ("acc", obs.acc),
                     ("base_pos", obs.base_pos), ("base_quat", obs.base_quat),
                     ("foot_force", obs.foot_force)):
            self.rec[k].append(v)
        ex = self.ex
        ex["qpos"].append(d.qpos.copy())
        ex["qvel"].append(d.qvel.copy())
        ex["angmom"].append(angmom)
        ex["theta"].append(theta)
        ex["z"].append(np.asarray(z, float))
        ex["walking"].append(walking)
        ex["solve_time_s"].append(info.get("solve_time_s", np.nan))
        ex["fallback"].append(bool(info.get("fallback_used", False)))
        ex["nlp_success"].append(bool(info.get("success", True)))
        self.status.append(str(info.get("status", "")))

    def run(self, sim: Simulator, name: str, dt: float) -> Run:
        rec, T = self.rec, len(self.rec["q"])
        recording = Recording(
            t=np.arange(T) * dt, q=np.array(rec["q"]), joint_names=list(sim.joint_names), dt=dt,
            q_cmd=np.array(rec["q_cmd"]).reshape(T, len(sim.joint_names)), gyro=np.array(rec["gyro"]),
            acc=np.array(rec["acc"]), base_pos=np.array(rec["base_pos"]),
            base_quat=np.array(rec["base_quat"]),
            foot_force=np.array(rec["foot_force"]), source=f"regen run {name}",
        )
        extras = {k: np.array(v) for k, v in self.ex.items()}
        extras["walking"] = extras["walking"].astype(bool)
        extras.update(status=self.status, fell=bool(sim.fallen), fall_time=sim.fall_time)
        if self.turned:
            extras["turned"] = True
        return Run(name, recording, extras)


def _command(replay: ActionReplay, policy: Policy, state_hist: list, k: int, obs, stabiliser,
             heading0: float):
    """Walking step ``k``'s servo targets -> (targets, theta, z, the policy's info); ``heading0``: the
    torso's heading when the walk started (the stabiliser's heading error is taken from it)."""
    theta, z, info = policy.command(np.array(state_hist), k)
    if z is None:
        z = replay.z_of_theta([theta])[0]
    cmd = replay.targets_from_z(np.asarray(z, float)[None])[0]
    if stabiliser is not None:
        err = float(np.angle(np.exp(1j * (yaw_from_quat(obs.base_quat)[0] - heading0))))
        cmd = np.clip(cmd + stabiliser.offset(obs.gyro, err), replay.q_lower, replay.q_upper)
    return cmd, theta, z, info


def _step_counts(sim: Simulator, control_dt: float, duration_s: float, blend_s: float) -> tuple:
    """Physics steps per control step, the blend's control steps and the run's control steps."""
    n_sub = int(round(control_dt / sim.sim_dt))
    if n_sub < 1 or abs(n_sub * sim.sim_dt - control_dt) > 1e-9:
        raise ConfigError("regen.control_dt", control_dt, f"a whole number of {sim.sim_dt} s physics steps")
    if not duration_s > 0:
        raise ConfigError("regen.duration_s", duration_s, "a positive number of seconds")
    n_blend = int(round(blend_s / control_dt))
    return n_sub, n_blend, n_blend + int(round(duration_s / control_dt))


def _turned(obs, heading0: float, limit_deg: float) -> bool:
    """Whether the torso's heading has turned farther than ``limit_deg`` from ``heading0``."""
    turn = np.degrees(np.angle(np.exp(1j * (yaw_from_quat(obs.base_quat)[0] - heading0))))
    return abs(turn) > limit_deg


def _first_history(sim: Simulator, policy: Policy, obs) -> tuple:
    """The policy's sensors, the angular momentum of the state ``obs`` reads, and the sensory history
    (newest first, ``policy.order`` entries) of a robot standing still at home."""
    sensors = check_sensors(getattr(policy, "sensors", ("gyro",)), "policy sensors")
    angmom = sim.robot.angular_momentum_mj(sim.data)
    state = observation_state(obs, sensors, angmom, np.zeros(3))
    return sensors, angmom, [state for _ in range(int(getattr(policy, "order", 2)))]


def _start(replay: ActionReplay) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The curve's point at ``theta0``, the recorded setting-off ((0, J) without one) and the posture the
    blend from home ends at (the setting-off's first command, else the curve's posture at ``theta0``)."""
    z0 = replay.z_of_theta([replay.theta0])[0]
    lead = np.empty((0, len(replay.home))) if replay.lead_in is None else np.asarray(replay.lead_in, float)
    return z0, lead, lead[0] if len(lead) else replay.targets_from_z(z0[None])[0]


def _check_finite(cmd: np.ndarray, name: str, k: int) -> None:
    if not np.isfinite(cmd).all():
        raise DataError(name, f"non-finite joint targets at control step {k}", "check the action's models")


def run_policy(
    sim: Simulator,
    replay: ActionReplay,
    policy: Policy,
    duration_s: float,
    name: str,
    control_dt: float = 0.01,
    blend_s: float = 1.0,
    max_joint_speed: float | None = None,
    progress: bool = False,
    stabiliser=None,
    stop_on_fall: bool = False,
    stop_heading_deg: float | None = None,
) -> Run:
    """Execute ``policy`` for ``duration_s`` of walking (after a ``blend_s`` blend from home); a Run.

    A fall does not stop the run (the simulator flags it; ``stop_on_fall``: it does, the run ends there);
    metrics cut at the fall time. ``stop_heading_deg``: the run also ends once the torso's heading has
    turned farther than that from the walk's start heading (``extras['turned']`` says so). ``stabiliser``:
    a feedback on the servo targets while walking (:mod:`hoapexp.regen.control.stabiliser`, bound to the
    robot's joints), added to each step's command (within the joint ranges; its heading error from the
    torso's heading when the walk starts); None: none. ``max_joint_speed``: rad/s (None: the robot's)."""
    n_sub, n_blend, T = _step_counts(sim, control_dt, duration_s, blend_s)
    obs = sim.reset()
    d = sim.data
    vmax = (sim.robot.spec.max_joint_speed if max_joint_speed is None else max_joint_speed) * sim.sim_dt
    policy.reset(replay.theta0)
    z0, lead, q_first = _start(replay)
    n_start = n_blend + len(lead)
    home = replay.home
    sensors, angmom, state_hist = _first_history(sim, policy, obs)
    out = _Recorder()
    prev_cmd = home.copy()
    applied = home.copy()  # the rate-limited target the actuators hold
    for k in tqdm(range(T + len(lead)), disable=not progress, desc=name, unit="step", mininterval=2.0):
        if k < n_start:  # the blend from home, then the recorded setting-off
            w = 0.5 - 0.5 * np.cos(np.pi * min(k + 1, n_blend) / n_blend) if n_blend else 1.0
            cmd = (1 - w) * home + w * q_first if k < n_blend else lead[k - n_blend]
            theta, z, info = replay.theta0, z0, {}
        else:
            if k == n_start:
                heading0 = float(yaw_from_quat(obs.base_quat)[0])
            cmd, theta, z, info = _command(replay, policy, state_hist, k - n_start, obs, stabiliser, heading0)
        _check_finite(cmd, name, k)
        # the state at the start of the step, with the command sent during it
        out.add(obs, d, cmd, angmom, theta, z, k >= n_start, info)
        targets = substep_targets(prev_cmd, cmd, applied, n_sub, vmax)
        for target in targets:
            obs = sim.step(target)
        applied = targets[-1]
        prev_cmd = cmd
        angmom = sim.robot.angular_momentum_mj(d)
        if stop_on_fall and sim.fallen:
            break
        if stop_heading_deg is not None and k >= n_start and _turned(obs, heading0, stop_heading_deg):
            out.turned = True
            break
        vel = (obs.base_pos - out.rec["base_pos"][-1]) / control_dt
        state_hist = [observation_state(obs, sensors, angmom, vel)] + state_hist[:-1]
    return out.run(sim, name, control_dt)


def subtree_angmom(sim: Simulator, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """(T, 3) MuJoCo's subtree angular momentum of the base body at the states (T, nq), (T, nv)."""
    m = sim.model
    d = mujoco.MjData(m)
    out = np.empty((len(qpos), 3))
    for i in range(len(qpos)):
        d.qpos[:] = qpos[i]
        d.qvel[:] = qvel[i]
        mujoco.mj_forward(m, d)
        out[i] = sim.robot.angular_momentum_mj(d)
    return out
