"""The fastest straight walk the pattern generator makes within the robot's joint speed limit: the physical
reference for every speed the walk study reports.

A sweep over the gait's step period, step length and swing height (the other settings as the session's):
each walk of ``steps`` steps is planned by :class:`~hoapexp.gait.generator.GaitGenerator` and simulated in
MuJoCo, and it counts where

- its planned targets stay within the joint speed limit over the walk (``within_limit``: the plan itself
  asks no joint to move faster; the generator's rate limiter then changes nothing), or, for the second
  figure, within it only after that rate limiter (``rate_limited``: what the generator sends);
- it stays up, and over the steady window (the walk less its first and last two steps) it keeps its
  heading within ``max_heading_deg`` and its path within ``max_heading_deg`` of straight ahead.

The ceiling is the fastest walk that counts, its speed measured as the replay's is (base displacement along
its start heading over the window's time).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np

from hoapexp.errors import ConfigError

#: the sweep's default grid: seconds per step, metres per step, swing heights in metres
PERIODS = (0.6, 0.5, 0.4, 0.35, 0.3, 0.25, 0.2)
LENGTHS = (0.03, 0.04, 0.05, 0.06, 0.07)
LIFTS = (0.02, 0.025)


@dataclass(frozen=True)
class GaitTrial:
    """One walk of the sweep and how it went."""

    step_period: float
    step_length: float
    lift: float
    peak_rate: float  # rad/s, the planned targets' fastest joint over the walk
    speed_m_s: float
    heading_deg: float
    path_deg: float  # the window's displacement against the start heading
    fell: bool

    def straight(self, max_heading_deg: float) -> bool:
        return (not self.fell and abs(self.heading_deg) <= max_heading_deg
                and abs(self.path_deg) <= max_heading_deg and self.speed_m_s > 0)


def walk_trial(robot, step_period: float, step_length: float, lift: float, steps: int = 12,
               double_support_ratio: float = 0.3, knee_bend: float = 1.0) -> GaitTrial:
    """Plan and simulate one straight walk (1 ms control, the recording's 100 Hz read out)."""
    from hoapexp.gait.footsteps import StepParams
    from hoapexp.gait.generator import GaitGenerator
    from hoapexp.regen.model.sensors import yaw_from_quat
    from hoapexp.sim.simulator import Simulator

    gen = GaitGenerator(robot, step=StepParams(step_length=step_length, step_period=step_period,
                                               double_support_ratio=double_support_ratio),
                        lift=lift, knee_bend=knee_bend, control_dt=1e-3)
    traj = gen.generate(["walk"], steps)
    walking = np.flatnonzero(traj.labels == traj.label_names.index("walk"))
    planned = traj.q_plan[walking]
    peak = float(np.abs(np.diff(planned, axis=0)).max() / gen.control_dt)
    sim = Simulator(gen.robot, sim_dt=1e-3)
    rec = sim.run(traj.q_cmd, record_every=10, progress=False)
    idx = np.unique(walking // 10)
    margin = int(round(2 * step_period / rec.dt))
    a, b = idx[0] + margin, idx[-1] - margin
    if b <= a + 1:
        raise ConfigError("steps", steps, "enough steps for a steady window (more than 4)")
    p, yaw = rec.base_pos, np.unwrap(yaw_from_quat(rec.base_quat)[:, 0])
    head = np.array([math.cos(yaw[a]), math.sin(yaw[a])])
    disp = p[b, :2] - p[a, :2]
    speed = float(disp @ head) / ((b - a) * rec.dt)
    path = math.degrees(math.atan2(float(disp @ np.array([-head[1], head[0]])), float(disp @ head)))
    if sim.fallen:
        speed = 0.0
    return GaitTrial(step_period, step_length, lift, peak, speed, math.degrees(yaw[b] - yaw[a]), path,
                     bool(sim.fallen))


def sweep(robot, periods=PERIODS, lengths=LENGTHS, lifts=LIFTS, steps: int = 12,
          double_support_ratio: float = 0.3, knee_bend: float = 1.0, progress: bool = False
          ) -> list[GaitTrial]:
    """Every walk of the grid, in order."""
    from hoapexp.progress import progress_bar

    grid = list(itertools.product(periods, lengths, lifts))
    return [walk_trial(robot, T, L, h, steps, double_support_ratio, knee_bend)
            for T, L, h in progress_bar(grid, desc="gait ceiling", unit="walk", progress=progress)]


def ceiling(trials: list[GaitTrial], max_joint_speed: float, max_heading_deg: float = 15.0) -> dict:
    """The fastest straight walk within the joint speed limit (``within_limit``) and the fastest after the
    generator's rate limiter (``rate_limited``), each as its trial's fields; None where no walk counts."""
    ok = [t for t in trials if t.straight(max_heading_deg)]
    within = [t for t in ok if t.peak_rate <= max_joint_speed]

    def best(ts: list[GaitTrial]) -> dict | None:
        return asdict(max(ts, key=lambda t: t.speed_m_s)) if ts else None

    return {"within_limit": best(within), "rate_limited": best(ok),
            "max_joint_speed": float(max_joint_speed), "max_heading_deg": float(max_heading_deg),
            "n_trials": len(trials), "n_straight": len(ok)}


def cached_ceiling(robot_name: str, max_joint_speed: float, double_support_ratio: float = 0.3,
                   knee_bend: float = 1.0, cache_dir=None, progress: bool = False) -> dict:
    """:func:`ceiling` of the default sweep for a registered robot, a stage of the cache (``gait_ceiling``:
    keyed by the robot's files, the gait's settings and the code that walks it)."""
    import mujoco

    from hoapexp.cache import code_hash, files_key, key_of, stage
    from hoapexp.robot.loader import load_robot
    from hoapexp.robot.registry import get_robot

    spec = get_robot(robot_name)
    key = key_of("gait_ceiling", robot_name, files_key(spec.model_file, spec.scene_file), PERIODS, LENGTHS,
                 LIFTS, float(max_joint_speed), float(double_support_ratio), float(knee_bend),
                 code_hash("hoapexp.gait", "hoapexp.sim.simulator", "hoapexp.robot"), mujoco.__version__)

    def compute() -> dict:
        trials = sweep(load_robot(robot_name), double_support_ratio=double_support_ratio,
                       knee_bend=knee_bend, progress=progress)
        return {**ceiling(trials, max_joint_speed), "trials": [asdict(t) for t in trials]}

    return stage("gait_ceiling", key, compute, cache_dir, label="gait ceiling")
