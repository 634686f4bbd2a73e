"""Footstep plans and their ZMP reference: walk forward, turn left/right, side-step left/right.

A plan is a list of :class:`Phase` (double or single support) with the feet's floor poses ``(x, y, yaw)``
(sole centres) at its start and end, the ZMP reference at its start and end, and an arm-swing signal.
The feet of this robot stand only about 1.3 cm apart, so turning and side-stepping move the *leading*
foot (the one on the side of the motion) first and let the other close up beside it: the feet never
cross or overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hoapexp.errors import ConfigError, require

LEFT, RIGHT = 0, 1
STEP_BEHAVIOURS = ("walk", "turn_left", "turn_right", "side_step_left", "side_step_right")


@dataclass(frozen=True)
class StepParams:
    """Footstep-plan parameters.

    step_length: forward advance of the body per step (m); each foot moves twice that, except the first
        and the closing step.
    lateral_step: sideways advance per side-step cycle (lead step + closing step), m.
    yaw_per_step: heading change per turning cycle (lead step + closing step), rad.
    step_period: duration of one step (single + double support), s.
    double_support_ratio: fraction of the step period spent on both feet.
    half_width: lateral distance of each foot from the centre line, m (the hip half-width; None: half the
        distance between the feet a behaviour starts from).
    zmp_inset: the single-support ZMP sits this far inside the foot centre (towards the other foot), m.
    shift_time: double support at the start and the end of a behaviour, when the weight moves from the
        middle onto the first support foot and back, s.
    pause: standing still after a behaviour (the transition to the next one), s.
    scale: the robot's leg over :data:`hoapexp.gait.body.REFERENCE_LEG`; step_length, lateral_step and
        zmp_inset are given for the reference leg and multiplied by it (the ``*_m`` properties).
    """

    step_length: float = 0.03
    lateral_step: float = 0.025
    yaw_per_step: float = 0.2
    step_period: float = 0.6
    double_support_ratio: float = 0.3
    half_width: float | None = None
    zmp_inset: float = 0.0
    shift_time: float = 0.6
    pause: float = 0.5
    scale: float = 1.0

    @property
    def step_m(self) -> float:
        return self.step_length * self.scale

    @property
    def lateral_m(self) -> float:
        return self.lateral_step * self.scale

    @property
    def inset_m(self) -> float:
        return self.zmp_inset * self.scale

    def validate(self) -> StepParams:
        require(0 <= abs(self.step_length) <= 0.08, "step_length", self.step_length, "|value| <= 0.08 m")
        require(0 <= self.lateral_step <= 0.05, "lateral_step", self.lateral_step, "in [0, 0.05] m")
        require(0 <= self.yaw_per_step <= 0.5, "yaw_per_step", self.yaw_per_step, "in [0, 0.5] rad")
        require(0.2 <= self.step_period <= 3.0, "step_period", self.step_period, "in [0.2, 3] s")
        require(
            0.05 <= self.double_support_ratio <= 0.8,
            "double_support_ratio",
            self.double_support_ratio,
            "in [0.05, 0.8]",
        )
        require(self.half_width is None or self.half_width > 0, "half_width", self.half_width,
                "None or > 0 m")
        require(self.zmp_inset >= 0 and (self.half_width is None or self.zmp_inset < self.half_width),
                "zmp_inset", self.zmp_inset, "in [0, half_width)")
        require(self.shift_time > 0, "shift_time", self.shift_time, "> 0 s")
        require(self.pause >= 0, "pause", self.pause, ">= 0 s")
        require(self.scale > 0, "scale", self.scale, "> 0 (leg length over the reference leg)")
        return self


@dataclass(frozen=True)
class Phase:
    """One support phase.

    kind: "double" or "single"; swing: the moving foot (LEFT/RIGHT) in single support, else -1;
    feet0/feet1: (2, 3) floor poses (x, y, yaw) of the left and right sole at the start/end;
    zmp0/zmp1: (2,) ZMP reference at the start/end (linear in between);
    arm0/arm1: arm-swing signal at the start/end (+1: left foot ahead, so the right arm swings forward);
    motion: the swing-foot trajectory kind ("step", or "kick" with its ``params``).
    """

    kind: str
    duration: float
    label: str
    feet0: np.ndarray
    feet1: np.ndarray
    zmp0: np.ndarray
    zmp1: np.ndarray
    swing: int = -1
    arm0: float = 0.0
    arm1: float = 0.0
    motion: str = "step"
    params: dict = field(default_factory=dict)


def foot_zmp(pose: np.ndarray, side: int, inset: float) -> np.ndarray:
    """(2,) single-support ZMP for a foot at floor pose (3,): its centre moved ``inset`` inwards."""
    x, y, yaw = pose
    toward = -1.0 if side == LEFT else 1.0  # the other foot lies to the right of the left foot
    return np.array([x - toward * inset * math.sin(yaw), y + toward * inset * math.cos(yaw)])


def feet_centre(feet: np.ndarray) -> tuple[np.ndarray, float]:
    """Mid-point (2,) and mean heading of the two feet (2, 3)."""
    yaw = math.atan2(math.sin(feet[0, 2]) + math.sin(feet[1, 2]), math.cos(feet[0, 2]) + math.cos(feet[1, 2]))
    return feet[:, :2].mean(axis=0), yaw


def _pose(centre: np.ndarray, yaw: float, side: int, half_width: float) -> np.ndarray:
    sgn = 1.0 if side == LEFT else -1.0
    return np.array(
        [centre[0] - sgn * half_width * math.sin(yaw), centre[1] + sgn * half_width * math.cos(yaw), yaw]
    )


def footstep_targets(
    kind: str, n_steps: int, feet: np.ndarray, p: StepParams
) -> list[tuple[int, np.ndarray]]:
    """The (side, floor pose (3,)) of every step of a behaviour, starting from the feet (2, 3) side by side.

    walk: n_steps alternating steps (left first) plus one closing step; turn/side-step: ceil(n_steps / 2)
    cycles of a lead step (the foot on the side of the motion) and a closing step.
    """
    if kind not in STEP_BEHAVIOURS:
        raise ConfigError("behaviour", kind, "one of " + ", ".join(STEP_BEHAVIOURS))
    require(n_steps >= 1, "steps_per_behaviour", n_steps, "an integer >= 1")
    c, yaw = feet_centre(feet)
    hw = p.half_width if p.half_width is not None else 0.5 * float(np.linalg.norm(feet[0, :2] - feet[1, :2]))
    out: list[tuple[int, np.ndarray]] = []
    if kind == "walk":
        fwd = np.array([math.cos(yaw), math.sin(yaw)])
        for i in range(1, n_steps + 1):
            side = LEFT if i % 2 else RIGHT
            out.append((side, _pose(c + i * p.step_m * fwd, yaw, side, hw)))
        last = RIGHT if n_steps % 2 else LEFT
        out.append((last, _pose(c + n_steps * p.step_m * fwd, yaw, last, hw)))
        return out
    lead = LEFT if kind.endswith("left") else RIGHT
    sgn = 1.0 if lead == LEFT else -1.0
    for _ in range(math.ceil(n_steps / 2)):
        if kind.startswith("turn"):
            yaw += sgn * p.yaw_per_step
        else:
            c = c + sgn * p.lateral_m * np.array([-math.sin(yaw), math.cos(yaw)])
        out.append((lead, _pose(c, yaw, lead, hw)))
        out.append((1 - lead, _pose(c, yaw, 1 - lead, hw)))
    return out


def step_phases(
    kind: str, n_steps: int, feet: np.ndarray, p: StepParams, label: str | None = None, lift: float = 0.025
) -> list[Phase]:
    """Support phases of one behaviour from standing to standing (feet (2, 3) side by side at the start).

    Weight shift onto the first support foot (``shift_time``), then per step a single support
    (``(1 - dsr) * step_period``) and a double support (``dsr * step_period``) that moves the ZMP to the
    foot just placed; at the end the ZMP returns to the middle and the robot stands for ``pause``.
    """
    p.validate()
    label = label or kind
    targets = footstep_targets(kind, n_steps, feet, p)
    t_ss = p.step_period * (1 - p.double_support_ratio)
    t_ds = p.step_period * p.double_support_ratio
    feet = np.array(feet, float)
    mid = feet[:, :2].mean(axis=0)
    first_support = 1 - targets[0][0]
    zmp = foot_zmp(feet[first_support], first_support, p.inset_m)
    phases = [Phase("double", p.shift_time, label, feet, feet, mid, zmp)]
    arm = 0.0
    is_walk = kind == "walk"
    for j, (side, pose) in enumerate(targets):
        support = 1 - side
        new = feet.copy()
        new[side] = pose
        closing = (j == len(targets) - 1) if is_walk else (side != targets[0][0])
        arm_end = 0.0 if closing else (1.0 if side == LEFT else -1.0)
        zmp_s = foot_zmp(feet[support], support, p.inset_m)
        phases.append(Phase("single", t_ss, label, feet, new, zmp_s, zmp_s, swing=side, arm0=arm,
                            arm1=arm_end, motion="step", params={"lift": lift}))
        feet, arm = new, arm_end
        if j + 1 < len(targets):  # the double support that moves the ZMP onto the next support foot
            nxt = 1 - targets[j + 1][0]
            phases.append(Phase("double", t_ds, label, feet, feet, zmp_s,
                                foot_zmp(feet[nxt], nxt, p.inset_m), arm0=arm, arm1=arm))
    last_zmp = phases[-1].zmp1
    mid = feet[:, :2].mean(axis=0)
    phases.append(Phase("double", p.shift_time, label, feet, feet, last_zmp, mid))
    if p.pause > 0:
        phases.append(Phase("double", p.pause, label, feet, feet, mid, mid))
    return phases


def relabel(phases: list[Phase], label: str) -> list[Phase]:
    """The same phases under another behaviour label."""
    return [replace(ph, label=label) for ph in phases]


def phase_boundaries(phases: list[Phase], dt: float) -> np.ndarray:
    """(P + 1,) sample index where each phase starts (rounded on the cumulative time, so no drift)."""
    t = np.concatenate([[0.0], np.cumsum([ph.duration for ph in phases])])
    return np.round(t / dt).astype(int)


def zmp_reference(phases: list[Phase], dt: float) -> np.ndarray:
    """(N, 2) ZMP reference sampled every ``dt`` seconds: linear across each phase."""
    b = phase_boundaries(phases, dt)
    out = np.empty((b[-1], 2))
    for ph, a, e in zip(phases, b[:-1], b[1:], strict=True):
        s = (np.arange(e - a) / max(e - a, 1))[:, None]
        out[a:e] = ph.zmp0 + s * (ph.zmp1 - ph.zmp0)
    return out


def support(phases: list[Phase], dt: float, idx: np.ndarray, zmp: np.ndarray, feet: np.ndarray) -> dict:
    """At plan samples ``idx`` (M,) of phases sampled every ``dt``, with the plan's ZMP (M, 2) and feet
    (M, 2, 3): the feet's support weights (the ZMP between them), the swing foot (-1 in double support), the
    time to touchdown, the fraction of the single support gone, whether it is a step."""
    b = phase_boundaries(phases, dt)
    M = len(idx)
    out = {"w": np.zeros((M, 2)), "swing": np.full(M, -1), "t_left": np.zeros(M), "s": np.zeros(M),
           "stepping": np.zeros(M, bool)}
    ph_of = np.searchsorted(b, idx, side="right") - 1
    for j, ph in enumerate(phases):
        sel = ph_of == j
        if not sel.any():
            continue
        if ph.kind == "single":
            out["swing"][sel] = ph.swing
            out["w"][sel, 1 - ph.swing] = 1.0
            out["t_left"][sel] = (b[j + 1] - idx[sel]) * dt
            out["s"][sel] = (idx[sel] - b[j]) / max(b[j + 1] - b[j], 1)
            out["stepping"][sel] = ph.motion == "step"
        else:
            f = feet[sel, :, :2]
            seg = f[:, 1] - f[:, 0]
            lam = np.einsum("ni,ni->n", zmp[sel] - f[:, 0], seg) / np.maximum(np.einsum("ni,ni->n", seg, seg),
                                                                               1e-12)
            lam = np.clip(lam, 0.0, 1.0)
            out["w"][sel, 0], out["w"][sel, 1] = 1 - lam, lam
    return out
