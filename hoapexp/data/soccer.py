"""The simulated soccer session (``data=soccer``): the papers' seven behaviours walked by the gait generator
in MuJoCo, recorded like the robot's own log, with the ground-truth behaviour of every sample.

Generation is deterministic (MuJoCo is; the sensor noise comes from ``seed``) and cached on disk under a
hash of the full configuration, the robot's model files, the MuJoCo version and the source of the code that
makes a session (:data:`SESSION_CODE`: a changed line of the gait generator is a new session), so a sweep
never simulates the same session twice. Cache writes are atomic (:meth:`Recording.save`).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import os
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hoapexp.cache import cache_root, code_hash, record
from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError, is_number, is_path, require, require_number
from hoapexp.gait.footsteps import StepParams
from hoapexp.gait.generator import BEHAVIOURS, ArmSwing, GaitGenerator
from hoapexp.gait.kick import KickParams
from hoapexp.robot.registry import get_robot

log = logging.getLogger(__name__)

#: the papers' session, in their order (the two walks share one label)
DEFAULT_BEHAVIOURS = ("walk", "turn_right", "turn_left", "walk", "side_step_right", "side_step_left", "kick")
#: the robots the session walks (the pattern generator reads their legs from the model: hoapexp.gait.body)
GAIT_ROBOTS = ("hoap2", "g1")
#: the modules whose source makes a session: their hash is part of the cache key
SESSION_CODE = ("hoapexp.gait", "hoapexp.sim.simulator", "hoapexp.robot", "hoapexp.data.soccer",
                "hoapexp.data.recording")
NOISE_CHANNELS = ("q", "gyro", "acc", "foot_force", "base_pos")
CONTROL_DT = 1e-3


class SoccerSession:
    """A data source yielding the simulated soccer session as a :class:`Recording`.

    Args:
        robot: registered robot name.
        behaviours: behaviour names in order (from ``walk, turn_left, turn_right, side_step_left,
            side_step_right, kick``); default: the papers' seven.
        steps_per_behaviour: footsteps per walking/turning/side-stepping behaviour (a kick is one kick).
        rate_hz: recording rate; 1000 / rate_hz must be a whole number of 1 ms control steps.
        noise_std: Gaussian sensor noise, one std for q, gyro and acc, or a dict per channel
            (keys from ``q, gyro, acc, foot_force, base_pos``).
        seed: seed of the sensor noise.
        cache_dir: where sessions are cached; default :func:`hoapexp.cache.default_cache_dir`; ``""``
            disables caching.
        progress: show a progress bar while simulating.
        step_length, lateral_step, yaw_per_step, step_period, double_support_ratio, lift, knee_bend,
        arm_swing, kick_foot, kick_reach: gait parameters (see :class:`StepParams`, :class:`KickParams`).
        allow_fall: return the recording even if the robot fell (otherwise a fall raises DataError).
        whole_body: correct the plan by its whole-body dynamics (:mod:`hoapexp.gait.dynamics`): its
            multibody ZMP brought to the reference, the servos' deflection under its joint torques added
            to the targets; null: the robot's default (``RobotSpec.whole_body``).
        balance: close the loop with the balance feedback (:mod:`hoapexp.gait.balance`: capture-point foot
            placement and ankle damping, gains from the robot's model); false: the plan's targets as they
            are (open loop).
    Attributes (after :meth:`load`): from_cache_ (bool), cache_path_ (Path or None), wall_time_ (s),
        fell_ (bool).
    """

    def __init__(
        self,
        robot: str = "hoap2",
        behaviours: list[str] | tuple[str, ...] = DEFAULT_BEHAVIOURS,
        steps_per_behaviour: int = 16,
        rate_hz: float = 100.0,
        noise_std: float | dict = 0.0,
        seed: int = 0,
        cache_dir: str | os.PathLike | None = None,
        progress: bool = True,
        step_length: float = 0.03,
        lateral_step: float = 0.025,
        yaw_per_step: float = 0.2,
        step_period: float = 0.6,
        double_support_ratio: float = 0.3,
        lift: float = 0.025,
        knee_bend: float = 1.0,
        arm_swing: float = 0.3,
        kick_foot: str = "right",
        kick_reach: float = 0.08,
        allow_fall: bool = False,
        balance: bool = False,
        whole_body: bool | None = None,
    ):
        self.robot = robot
        self.behaviours = behaviours
        self.steps_per_behaviour = steps_per_behaviour
        self.rate_hz = rate_hz
        self.noise_std = noise_std
        self.seed = seed
        self.cache_dir = cache_dir
        self.progress = progress
        self.step_length = step_length
        self.lateral_step = lateral_step
        self.yaw_per_step = yaw_per_step
        self.step_period = step_period
        self.double_support_ratio = double_support_ratio
        self.lift = lift
        self.knee_bend = knee_bend
        self.arm_swing = arm_swing
        self.kick_foot = kick_foot
        self.kick_reach = kick_reach
        self.allow_fall = allow_fall
        self.balance = balance
        self.whole_body = whole_body

    # ------------------------------------------------------------------ configuration
    def _noise(self) -> dict[str, float]:
        ns = self.noise_std
        if is_number(ns):
            require(np.isfinite(ns) and ns >= 0, "noise_std", ns, "a std >= 0 or a dict of them")
            return {k: float(ns) for k in ("q", "gyro", "acc")} if ns > 0 else {}
        if not hasattr(ns, "items"):
            raise ConfigError("noise_std", ns, "a std >= 0 or a dict {channel: std}")
        out = {}
        for k, v in ns.items():
            require(k in NOISE_CHANNELS, f"noise_std.{k}", v, "channels: " + ", ".join(NOISE_CHANNELS))
            require(
                isinstance(v, int | float) and np.isfinite(v) and v >= 0, f"noise_std.{k}", v, "a std >= 0"
            )
            if v > 0:
                out[str(k)] = float(v)
        return dict(sorted(out.items()))

    def _record_every(self) -> int:
        r = self.rate_hz
        require(is_number(r) and np.isfinite(r) and r > 0, "rate_hz", r, "a positive rate in Hz")
        every = int(round(1.0 / (r * CONTROL_DT)))
        require(
            every >= 1 and abs(every * r * CONTROL_DT - 1) < 1e-9,
            "rate_hz",
            r,
            "1000 Hz divided by a whole number (1000, 500, 200, 100, 50, ...)",
        )
        return every

    def check_params(self) -> None:
        """The runner's config check (before any work): see :meth:`validate`."""
        self.validate()

    #: the session's lengths and angles: each a real number (its range is checked where it is used)
    NUMBERS = ("step_length", "lateral_step", "yaw_per_step", "step_period", "double_support_ratio", "lift",
               "knee_bend", "arm_swing", "kick_reach")

    def validate(self) -> SoccerSession:
        """Raise :class:`ConfigError` for a bad configuration (nothing is simulated)."""
        require(isinstance(self.robot, str) and self.robot in GAIT_ROBOTS, "robot", self.robot,
                "a robot the session's gait walks: " + ", ".join(GAIT_ROBOTS)
                + " (other robots: task=info loads their model)")
        for key in self.NUMBERS:
            require_number(key, getattr(self, key), "a number")
        require(isinstance(self.progress, bool), "progress", self.progress, "true or false")
        require(self.cache_dir is None or self.cache_dir == "" or is_path(self.cache_dir), "cache_dir",
                self.cache_dir, "null (the default folder), '' (no cache) or a folder path")
        b = self.behaviours
        # any sequence of names (Hydra passes a ListConfig), but not one string
        require(
            isinstance(b, Sequence) and not isinstance(b, str) and len(b) > 0,
            "behaviours",
            b,
            "a non-empty list of behaviour names",
        )
        for name in b:
            require(name in BEHAVIOURS, "behaviours", name, "one of " + ", ".join(BEHAVIOURS))
        s = self.steps_per_behaviour
        require(
            isinstance(s, int | np.integer) and not isinstance(s, bool) and s >= 1,
            "steps_per_behaviour",
            s,
            "an integer >= 1",
        )
        self._record_every()
        self._noise()
        seed = self.seed
        require(isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0, "seed", seed,
                "an integer >= 0")
        require(
            0.05 <= self.arm_swing <= 1.0 or self.arm_swing == 0,
            "arm_swing",
            self.arm_swing,
            "0 or in [0.05, 1] rad",
        )
        require(self.lift >= 0.02, "lift", self.lift, ">= 0.02 m (lower swing heights scuff the toes)")
        require(0.3 <= self.knee_bend <= 1.6, "knee_bend", self.knee_bend, "in [0.3, 1.6] rad")
        require(isinstance(self.allow_fall, bool), "allow_fall", self.allow_fall, "true or false")
        require(isinstance(self.balance, bool), "balance", self.balance, "true (balance feedback) or false")
        require(self.whole_body is None or isinstance(self.whole_body, bool), "whole_body", self.whole_body,
                "null (the robot's default), true or false")
        self._step_params().validate()
        try:
            self._kick_params().validate()
        except ConfigError as exc:  # the kick's keys as this config names them: kick.foot -> kick_foot
            raise ConfigError(exc.key.replace("kick.", "kick_"), exc.value, exc.allowed) from None
        return self

    def _whole_body(self) -> bool:
        return bool(get_robot(self.robot).whole_body if self.whole_body is None else self.whole_body)

    def _step_params(self) -> StepParams:
        return StepParams(
            step_length=self.step_length,
            lateral_step=self.lateral_step,
            yaw_per_step=self.yaw_per_step,
            step_period=self.step_period,
            double_support_ratio=self.double_support_ratio,
        )

    def _kick_params(self) -> KickParams:
        return KickParams(foot=self.kick_foot, reach=self.kick_reach)

    def config(self) -> dict:
        """Everything that determines the recording (not ``cache_dir`` or ``progress``)."""
        return {
            "robot": self.robot,
            "behaviours": [str(b) for b in self.behaviours],
            "steps_per_behaviour": int(self.steps_per_behaviour),
            "rate_hz": float(self.rate_hz),
            "noise_std": self._noise(),
            "seed": int(self.seed),
            "step_length": float(self.step_length),
            "lateral_step": float(self.lateral_step),
            "yaw_per_step": float(self.yaw_per_step),
            "step_period": float(self.step_period),
            "double_support_ratio": float(self.double_support_ratio),
            "lift": float(self.lift),
            "knee_bend": float(self.knee_bend),
            "arm_swing": float(self.arm_swing),
            "kick_foot": self.kick_foot,
            "kick_reach": float(self.kick_reach),
            "allow_fall": bool(self.allow_fall),
            "balance": bool(self.balance),
            "whole_body": self._whole_body(),
            "code": code_hash(*SESSION_CODE),
        }

    def cache_key(self) -> str:
        """Hex digest of the configuration, the robot's model files and the MuJoCo version (another
        MuJoCo simulates another session)."""
        import mujoco

        spec = get_robot(self.robot)
        h = hashlib.sha256(json.dumps(self.config(), sort_keys=True).encode())
        h.update(mujoco.__version__.encode())
        for f in (spec.model_file, spec.scene_file):
            h.update(Path(f).read_bytes())
        return h.hexdigest()[:20]

    def cache_path(self) -> Path | None:
        if self.cache_dir == "":
            return None
        root = cache_root(self.cache_dir)
        return None if root is None else root / f"soccer-{self.cache_key()}.npz"

    # ------------------------------------------------------------------ data
    def load(self) -> Recording:
        """The session's Recording: from the cache when it holds this configuration, else simulated."""
        self.validate()
        path = self.cache_path()
        self.cache_path_ = path
        if path is None:
            return self._load_or_generate(None)
        # parallel sweep jobs asking for the same session simulate it once: the others wait, then read it
        path.parent.mkdir(parents=True, exist_ok=True)
        lock_path = path.with_suffix(".lock")
        with open(lock_path, "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                return self._load_or_generate(path)
            finally:
                # leave no lock file behind; at worst a job arriving just now simulates the session again
                lock_path.unlink(missing_ok=True)
                fcntl.flock(lock, fcntl.LOCK_UN)

    def _load_or_generate(self, path: Path | None) -> Recording:
        t0 = time.perf_counter()
        if path is not None and path.is_file():
            try:
                rec = Recording.load(path).validate()
                z = rec.base_pos[:, 2]
                self.from_cache_, self.fell_ = True, bool(z.min() < 0.7 * z[0])
                self.wall_time_ = time.perf_counter() - t0
                log.info("soccer session from cache %s (%d samples)", path, rec.n_samples)
                record("session", path.stem, "reused", self.wall_time_)
                return rec
            except DataError as e:  # a damaged cache file is regenerated, not trusted
                log.warning("ignoring unreadable cache %s: %s", path, e)
        rec = self.generate()
        self.from_cache_ = False
        if path is not None:
            rec.save(path)
        self.wall_time_ = time.perf_counter() - t0
        record("session", path.stem if path else "", "computed" if path else "uncached", self.wall_time_)
        log.info(
            "soccer session simulated in %.1f s (%d samples)%s",
            self.wall_time_,
            rec.n_samples,
            f", cached at {path}" if path else "",
        )
        return rec

    def generate(self, simulator=None) -> Recording:
        """Plan, simulate and record the session (no cache). ``simulator``: a callable (robot, sim_dt) ->
        :class:`~hoapexp.sim.simulator.Simulator` to run it on (a perturbed model, a push); the default
        simulator otherwise."""
        from hoapexp.gait.balance import BalanceFeedback
        from hoapexp.sim.simulator import Simulator  # the simulator is only needed when generating

        self.validate()
        a = self.arm_swing
        arms = ArmSwing(pitch=a, roll=a / 3, yaw=a / 2, elbow=a)
        gen = GaitGenerator(
            self.robot,
            step=self._step_params(),
            kick=self._kick_params(),
            arms=arms,
            lift=self.lift,
            knee_bend=self.knee_bend,
            control_dt=CONTROL_DT,
            whole_body=self._whole_body(),
        )
        traj = gen.generate(list(self.behaviours), int(self.steps_per_behaviour))
        sim = (simulator or Simulator)(gen.robot, sim_dt=CONTROL_DT)
        feedback = BalanceFeedback(traj, gen.com_height(), gen.robot) if self.balance else None
        rec = sim.run(
            traj.q_cmd,
            traj.labels,
            traj.label_names,
            record_every=self._record_every(),
            progress=self.progress,
            source=f"soccer session {self.cache_key()}",
            feedback=feedback,
        )
        self.fell_ = sim.fallen
        if sim.fallen:
            k = int(round(sim.fall_time / rec.dt))
            what = traj.label_names[int(rec.labels[min(k, rec.n_samples - 1)])]
            msg = f"the robot fell at t = {sim.fall_time:.2f} s during '{what}'"
            if not self.allow_fall:
                raise DataError(
                    "soccer session",
                    msg,
                    "use shorter or slower steps, more double support, or allow_fall=true",
                )
            log.warning("soccer session: %s", msg)
        rng = np.random.default_rng(self.seed)
        for ch, std in self._noise().items():
            v = getattr(rec, ch)
            noisy = v + rng.normal(0.0, std, size=v.shape)
            setattr(rec, ch, np.maximum(noisy, 0.0) if ch == "foot_force" else noisy)  # forces push only
        return rec.validate()
