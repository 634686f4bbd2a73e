"""How well a run walked, and the dynamics cross-check (Pinocchio against MuJoCo).

All figures are over the walking part of a run (after the blend from home) up to the fall, if any:

- ``gyro_rms`` (3,): RMS of each gyro axis (rad/s, IMU frame).
- ``distance_m``: displacement of the base along the heading it had when the walk started (x forward);
  ``lateral_drift_m``: displacement across it (+ left); ``speed_m_s``: distance / walking time;
  ``heading_drift_deg``: change of the base's yaw. Against a reference walk (the 1x replay), a run's
  distance and speed are taken along the way the reference travelled (:func:`travel_m`): forward for a walk,
  sideways for a side-step; ``distance_ratio`` and ``speed_ratio`` are those over the reference's.
- ``angmom_rms``: RMS of the norm of the centroidal angular momentum (kg m^2/s) that Pinocchio computes from
  the recorded states (qpos, qvel of every control step), and per axis ``angmom_rms_xyz``.
- ``angmom_max_abs_diff``: largest ||h_pin - h_mj|| against MuJoCo's subtree angular momentum of the base
  body at the same states; ``angmom_max_rel_diff``: the largest of ||h_pin - h_mj|| / ||h_mj|| over the
  states whose momentum is at least 1 % of the run's RMS (below that the ratio measures rounding, not
  agreement); target below 1e-6.
- ``solve_ms_median``, ``solve_ms_p95``: per-step optimiser time; ``nlp_fallbacks``: steps where the NLP
  failed and the grid answered.
"""

from __future__ import annotations

import numpy as np

from hoapexp.regen.control.execute import Run, subtree_angmom
from hoapexp.regen.model.sensors import yaw_from_quat
from hoapexp.sim.simulator import Simulator


def yaw_of(quat_wxyz: np.ndarray) -> np.ndarray:
    """(T, 4) w x y z -> (T,) yaw (rad), unwrapped."""
    return np.unwrap(yaw_from_quat(quat_wxyz)[:, 0])


def walking_window(run: Run) -> np.ndarray:
    """Indices of the walking samples up to the fall."""
    walking = np.asarray(run.extras["walking"], bool)
    if run.extras.get("fell") and run.extras.get("fall_time") is not None:
        walking &= run.recording.t < float(run.extras["fall_time"])
    idx = np.flatnonzero(walking)
    return idx if len(idx) >= 2 else np.flatnonzero(np.asarray(run.extras["walking"], bool))[:2]


def angular_momenta(sim: Simulator, run: Run, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) Pinocchio centroidal and (N, 3) MuJoCo subtree angular momenta at the states idx."""
    qpos, qvel = run.extras["qpos"][idx], run.extras["qvel"][idx]
    h_pin = np.array(
        [sim.robot.centroidal_angular_momentum_pin(qp, qv) for qp, qv in zip(qpos, qvel, strict=True)]
    )
    return h_pin, subtree_angmom(sim, qpos, qvel)


def walk_summary(run: Run) -> dict:
    """The figures of a run that need no dynamics (the module docstring's less the angular momenta and the
    solve times): gyro RMS, distance, lateral drift, speed, heading change, fall, walked time, phase rate."""
    rec = run.recording
    idx = walking_window(run)
    g = rec.gyro[idx]
    p = rec.base_pos[idx]
    yaw = yaw_of(rec.base_quat[idx])
    heading = np.array([np.cos(yaw[0]), np.sin(yaw[0])])
    disp = p[-1, :2] - p[0, :2]
    dist = float(disp @ heading)
    dur = float(rec.t[idx[-1]] - rec.t[idx[0]])
    theta = np.asarray(run.extras["theta"], float)[idx]
    return {
        "gyro_rms": np.sqrt(np.mean(g**2, axis=0)).tolist(),
        "distance_m": dist,
        "lateral_drift_m": float(disp @ np.array([-heading[1], heading[0]])),
        "speed_m_s": dist / dur if dur > 0 else 0.0,
        "heading_drift_deg": float(np.degrees(yaw[-1] - yaw[0])),
        "fell": bool(run.extras.get("fell", False)),
        "fall_time_s": run.extras.get("fall_time"),
        "walked_s": dur,
        "phase_rate_rad_s": float((theta[-1] - theta[0]) / dur) if dur > 0 else 0.0,
        "n_steps": int(len(idx)),
    }


def walk_metrics(sim: Simulator, run: Run) -> dict:
    """The figures of the module docstring for one run, as a JSON-able dict."""
    idx = walking_window(run)
    out = walk_summary(run)
    h_pin, h_mj = angular_momenta(sim, run, idx)
    diff = np.linalg.norm(h_pin - h_mj, axis=1)
    norm = np.linalg.norm(h_mj, axis=1)
    rms = float(np.sqrt(np.mean(np.linalg.norm(h_pin, axis=1) ** 2)))
    sig = norm >= 0.01 * max(rms, 1e-300)
    rel = float(np.max(diff[sig] / norm[sig])) if sig.any() else 0.0
    n_steps = out.pop("n_steps")
    out.update(angmom_rms=rms, angmom_rms_xyz=np.sqrt(np.mean(h_pin**2, axis=0)).tolist(),
               angmom_max_abs_diff=float(diff.max()), angmom_max_rel_diff=rel, n_steps=n_steps)
    st = np.asarray(run.extras["solve_time_s"], float)[idx]
    st = st[np.isfinite(st)]
    if st.size:
        out.update(
            solve_ms_median=float(np.median(st) * 1e3),
            solve_ms_p95=float(np.percentile(st, 95) * 1e3),
            solve_ms_max=float(st.max() * 1e3),
        )
        fb = np.asarray(run.extras["fallback"], bool)[idx]
        out.update(nlp_fallbacks=int(fb.sum()), nlp_steps=int(st.size))
    return out


def travel_m(m: dict, ref: dict) -> float:
    """The displacement of the walk ``m`` along the direction the reference walk ``ref`` travelled (both in
    their start-heading frames: ``distance_m`` forward, ``lateral_drift_m`` left); ``m``'s forward distance
    where the reference did not move."""
    d = np.array([ref["distance_m"], ref.get("lateral_drift_m", 0.0)], float)
    n = float(np.linalg.norm(d))
    if n == 0:
        return float(m["distance_m"])
    return float(np.array([m["distance_m"], m.get("lateral_drift_m", 0.0)], float) @ d / n)


def travel_speed(m: dict, ref: dict) -> float:
    """:func:`travel_m` over the walking time (m/s), 0 for a walk of no time."""
    return travel_m(m, ref) / m["walked_s"] if m["walked_s"] > 0 else 0.0


def speed_ratio(m: dict, ref: dict) -> float:
    """The walk's speed along the reference's direction of travel over the reference's own."""
    v = travel_speed(ref, ref)
    return travel_speed(m, ref) / v if v > 0 else float("nan")


def ratios(opt: dict, base: dict) -> dict:
    """Optimised over baseline: gyro RMS per axis, angular momentum RMS, distance along the baseline's
    direction of travel."""
    g = [o / b if b > 0 else float("nan") for o, b in zip(opt["gyro_rms"], base["gyro_rms"], strict=True)]
    far = travel_m(base, base)
    return {
        "gyro_rms_ratio": g,
        "angmom_rms_ratio": opt["angmom_rms"] / base["angmom_rms"]
        if base["angmom_rms"] > 0
        else float("nan"),
        "distance_ratio": travel_m(opt, base) / far if far != 0 else float("nan"),
    }
