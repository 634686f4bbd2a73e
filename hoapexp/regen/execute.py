"""Running a phase (or latent) controller on the robot in MuJoCo, and saving what it did.

Timing: one control step every ``control_dt`` (the recording rate, 100 Hz); the physics runs at the
simulator's 1 kHz. Within a control step the target moves linearly from the previous command to the new one
(no 10 ms staircase), and every physics step is rate-limited to the robot's joint speed (5 rad/s), as the
gait generator's targets are. The run starts at ``home`` and blends smoothly (raised cosine) into the first
posture over ``blend_s`` before the phase starts to move, so the robot does not fall at t = 0.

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
from hoapexp.regen.replay import ActionReplay
from hoapexp.regen.sensors import check_sensors, observation_state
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
    """What picks each control step's phase. ``reset(theta0)`` once, then ``command(gyro_hist, k)``:
    gyro_hist (order, ns) sensory states, newest first -> (theta_k, z_k or None, info dict). The state's
    channels are the policy's ``sensors`` (:mod:`hoapexp.regen.sensors`; the gyro alone, ns = 3, unless
    the policy's F senses more)."""

    order: int = 2
    sensors: tuple[str, ...] = ("gyro",)

    def reset(self, theta0: float) -> None:
        raise NotImplementedError

    def command(self, gyro_hist: np.ndarray, k: int) -> tuple[float, np.ndarray | None, dict]:
        raise NotImplementedError


class ConstantRate(Policy):
    """The plain replay: theta advances by ``rate * dt`` every step."""

    def __init__(self, step: float):
        if not step > 0:
            raise ConfigError("regen.speed", step, "a positive phase step")
        self.step = float(step)

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)

    def command(self, gyro_hist, k):
        self.theta += self.step
        return self.theta, None, {}


class RandomRate(Policy):
    """Exploration: theta advances by a random step in (low, eps_theta] (uniform, seeded), a new step drawn
    every ``hold`` control steps (1: every step; longer holds let F see what a sustained change of rate
    does, which a receding-horizon objective asks of it)."""

    def __init__(self, eps_theta: float, seed: int, low: float = 0.0, hold: int = 1):
        # hold is checked where it comes from: LoopSettings (regen.explore_hold_steps)
        self.eps_theta, self.seed, self.low, self.hold = float(eps_theta), int(seed), float(low), hold

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)
        self.rng = np.random.default_rng(self.seed)

    def command(self, gyro_hist, k):
        if k % self.hold == 0:
            # uniform on (low, eps]: 1 - U[0, 1) is in (0, 1]
            self.step = self.low + (self.eps_theta - self.low) * (1.0 - self.rng.random())
        self.theta += self.step
        return self.theta, None, {}


class RandomLatent(RandomRate):
    """Exploration for the latent optimiser's F: the phase as :class:`RandomRate`, and the latent point off
    the action's curve, ``z = curve(theta) + radius * e``. A new offset ``e`` is drawn uniformly in the unit
    ball every ``hold`` control steps, and ``e`` moves linearly from the last one to it over those steps, so
    F sees postures inside the optimiser's tube, not only on its curve. ``curve`` maps (N,) phases to (N, 3)
    points; ``feasible(z)`` says whether a point's decoded joints are inside their limits (an offset that
    leaves them is halved until they hold, at most 6 times, else dropped)."""

    def __init__(self, eps_theta: float, seed: int, radius: float, curve, feasible, low: float = 0.0,
                 hold: int = 1):
        super().__init__(eps_theta, seed, low=low, hold=hold)
        self.radius, self.curve, self.feasible = float(radius), curve, feasible

    def reset(self, theta0: float) -> None:
        super().reset(theta0)
        self.e_from = self.e_to = np.zeros(3)

    def _ball(self) -> np.ndarray:
        v = self.rng.normal(size=3)
        return v / max(np.linalg.norm(v), 1e-12) * self.rng.random() ** (1.0 / 3.0)

    def command(self, gyro_hist, k):
        if k % self.hold == 0:
            self.e_from, self.e_to = self.e_to, self._ball()
        theta, _, info = super().command(gyro_hist, k)
        w = (k % self.hold + 1) / self.hold
        e = (1.0 - w) * self.e_from + w * self.e_to
        c = self.curve(np.array([theta]))[0]
        for _ in range(6):
            z = c + self.radius * e
            if self.feasible(z):
                return theta, z, info
            e = 0.5 * e
        return theta, c, info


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


def run_policy(
    sim: Simulator,
    replay: ActionReplay,
    policy: Policy,
    duration_s: float,
    name: str,
    control_dt: float = 0.01,
    blend_s: float = 1.0,
    max_joint_speed: float = 5.0,
    progress: bool = False,
) -> Run:
    """Execute ``policy`` for ``duration_s`` of walking (after a ``blend_s`` blend from home); a Run.

    A fall does not stop the run (the simulator flags it); metrics cut at the fall time.
    """
    n_sub = int(round(control_dt / sim.sim_dt))
    if n_sub < 1 or abs(n_sub * sim.sim_dt - control_dt) > 1e-9:
        raise ConfigError("regen.control_dt", control_dt, f"a whole number of {sim.sim_dt} s physics steps")
    if not duration_s > 0:
        raise ConfigError("regen.duration_s", duration_s, "a positive number of seconds")
    n_blend = int(round(blend_s / control_dt))
    n_walk = int(round(duration_s / control_dt))
    T = n_blend + n_walk
    obs = sim.reset()
    d = sim.data
    J = len(sim.joint_names)
    vmax = max_joint_speed * sim.sim_dt
    policy.reset(replay.theta0)
    z0 = replay.z_of_theta([replay.theta0])[0]
    q_first = replay.targets_from_z(z0[None])[0]
    home = replay.home
    order = int(getattr(policy, "order", 2))
    sensors = check_sensors(getattr(policy, "sensors", ("gyro",)), "policy sensors")

    rec = {k: [] for k in ("q", "q_cmd", "gyro", "acc", "base_pos", "base_quat", "foot_force")}
    ex = {k: [] for k in (*EXTRA_KEYS, *OPTIONAL_KEYS)}
    status: list[str] = []
    angmom = sim.robot.angular_momentum_mj(d)  # of the state obs reads
    gyro_hist = [observation_state(obs, sensors, angmom) for _ in range(order)]  # newest first
    prev_cmd = home.copy()
    applied = home.copy()  # the rate-limited target the actuators hold
    for k in tqdm(range(T), disable=not progress, desc=name, unit="step", mininterval=2.0):
        info: dict = {}
        if k < n_blend:
            w = 0.5 - 0.5 * np.cos(np.pi * (k + 1) / n_blend)
            cmd = (1 - w) * home + w * q_first
            theta, z = replay.theta0, z0
        else:
            theta, z, info = policy.command(np.array(gyro_hist), k - n_blend)
            if z is None:
                z = replay.z_of_theta([theta])[0]
            cmd = replay.targets_from_z(np.asarray(z, float)[None])[0]
        if not np.isfinite(cmd).all():
            raise DataError(
                name, f"non-finite joint targets at control step {k}", "check the action's models"
            )
        # the state at the start of the step, with the command sent during it
        rec["q"].append(obs.q)
        rec["q_cmd"].append(cmd)
        rec["gyro"].append(obs.gyro)
        rec["acc"].append(obs.acc)
        rec["base_pos"].append(obs.base_pos)
        rec["base_quat"].append(obs.base_quat)
        rec["foot_force"].append(obs.foot_force)
        ex["qpos"].append(d.qpos.copy())
        ex["qvel"].append(d.qvel.copy())
        ex["angmom"].append(angmom)
        ex["theta"].append(theta)
        ex["z"].append(np.asarray(z, float))
        ex["walking"].append(k >= n_blend)
        ex["solve_time_s"].append(info.get("solve_time_s", np.nan))
        ex["fallback"].append(bool(info.get("fallback_used", False)))
        ex["nlp_success"].append(bool(info.get("success", True)))
        status.append(str(info.get("status", "")))
        targets = substep_targets(prev_cmd, cmd, applied, n_sub, vmax)
        for target in targets:
            obs = sim.step(target)
        applied = targets[-1]
        prev_cmd = cmd
        angmom = sim.robot.angular_momentum_mj(d)
        gyro_hist = [observation_state(obs, sensors, angmom)] + gyro_hist[:-1]
    dt = control_dt
    recording = Recording(
        t=np.arange(T) * dt,
        q=np.array(rec["q"]),
        joint_names=list(sim.joint_names),
        dt=dt,
        q_cmd=np.array(rec["q_cmd"]).reshape(T, J),
        gyro=np.array(rec["gyro"]),
        acc=np.array(rec["acc"]),
        base_pos=np.array(rec["base_pos"]),
        base_quat=np.array(rec["base_quat"]),
        foot_force=np.array(rec["foot_force"]),
        source=f"regen run {name}",
    )
    extras = {k: np.array(v) for k, v in ex.items()}
    extras["walking"] = extras["walking"].astype(bool)
    extras.update(status=status, fell=bool(sim.fallen), fall_time=sim.fall_time)
    return Run(name, recording, extras)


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
