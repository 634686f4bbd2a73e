"""What the robot's joint speed limit allows a faster walk: the joint rates a k-times replay of the walk's
servo targets ask for, and the ceiling, the fastest straight walk the pattern generator itself makes
within the limit (the 5 rad/s of ``robots/hoap2/README.md``).

    python benchmarks/bench_gait_limits.py [--run DIR] [--speeds 1 1.5 2 3] [--no-ceiling]

DIR: a walk_opt run folder (its config and segmentation). The replay is rebuilt as the run built it; its
targets are sampled over one cycle of the phase and differentiated, times the phase rate and the factor.
With every joint's excursion kept, a factor k is followable where k x the 1x peak rate stays under the
limit: printed is that highest factor, and per factor the share of the cycle some leg joint is over it.

The ceiling (:mod:`hoapexp.gait.ceiling`): a sweep of step period, step length and swing height, each walk
simulated in MuJoCo; a walk counts where it stays up and keeps its heading and its path within 15 degrees
over the steady window. Printed: the fastest whose planned targets stay within the limit, and the fastest
as the generator sends its targets (rate-limited to the limit), in m/s and over the 1x replay's speed
(DIR's, else the generator's own default walk's).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def rates(replay) -> tuple[list[str], np.ndarray]:
    """(leg joint names, (n, J) the 1x servo target rates, rad/s) over one cycle of the replay's phase."""
    from hoapexp.regen.replay.limits import target_rates

    dq = target_rates(replay)
    legs = [i for i, name in enumerate(replay.joint_names) if "leg" in name]
    return [replay.joint_names[i] for i in legs], dq[:, legs]


def report(names: list[str], dq: np.ndarray, speeds: list[float], limit: float) -> str:
    peak = np.abs(dq).max(axis=0)
    worst = int(np.argmax(peak))
    lines = [f"joint speed limit {limit:g} rad/s; the 1x replay's peak leg joint rate {peak[worst]:.2f} "
             f"rad/s ({names[worst]}): a replay of the same excursions is followable up to "
             f"{limit / peak[worst]:.2f}x"]
    for k in speeds:
        over = np.abs(dq) * k > limit
        n_over = int(over.any(axis=0).sum())
        lines.append(f"  x{k:g}: peak {peak.max() * k:.2f} rad/s, {n_over} of {len(names)} leg joints over "
                     f"the limit, {100 * over.any(axis=1).mean():.0f}% of the cycle")
    each = ", ".join(f"{n} {p:.2f}" for n, p in zip(names, peak, strict=True))
    lines.append(f"per leg joint, 1x peak rate (rad/s): {each}")
    return "\n".join(lines)


def ceiling_report(c: dict, reference: float, what: str) -> str:
    """The ceiling's two figures against the 1x speed ``reference`` (m/s) of ``what``."""
    lines = [f"the pattern generator's ceiling ({c['n_trials']} walks: step period x step length x swing "
             f"height; {c['n_straight']} stay up and straight within {c['max_heading_deg']:g} degrees), "
             f"against {what} ({reference:.4f} m/s):"]
    for key, label in (("within_limit", "planned within the limit"),
                       ("rate_limited", "as sent, rate-limited to the limit")):
        t = c.get(key)
        if t is None:
            lines.append(f"  {label}: no walk counts")
            continue
        lines.append(f"  {label}: {t['speed_m_s']:.4f} m/s = {t['speed_m_s'] / reference:.2f}x (step "
                     f"{t['step_period']:g} s, {t['step_length']:g} m, swing {t['lift']:g} m; planned peak "
                     f"{t['peak_rate']:.2f} rad/s; heading {t['heading_deg']:+.1f} deg)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default=None, help="a walk_opt run folder")
    ap.add_argument("--speeds", type=float, nargs="+", default=[1.0, 1.5, 2.0, 3.0])
    ap.add_argument("--no-ceiling", action="store_true", help="leave out the pattern generator's sweep")
    a = ap.parse_args(argv)
    from hoapexp.gait.ceiling import cached_ceiling, walk_trial
    from hoapexp.robot.loader import load_robot

    limit, reference, what = 5.0, None, "the generator's default walk (0.6 s, 0.03 m)"
    robot, dsr, knee = "hoap2", 0.3, 1.0
    if a.run:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_lookahead import load_replay

        _, replay, s, cfg = load_replay(Path(a.run))
        limit = float(s.max_joint_speed)
        names, dq = rates(replay)
        print(report(names, dq, a.speeds, limit))
        data = cfg.get("data", {})
        dsr, knee = float(data.get("double_support_ratio", dsr)), float(data.get("knee_bend", knee))
        metrics = Path(a.run) / "metrics.json"
        if metrics.is_file():
            reference = json.loads(metrics.read_text())["baseline"]["speed_m_s"]
            what = "the 1x replay"
    if a.no_ceiling:
        return 0
    if reference is None:
        reference = walk_trial(load_robot(robot), 0.6, 0.03, 0.025, double_support_ratio=dsr,
                               knee_bend=knee).speed_m_s
    c = cached_ceiling(robot, limit, dsr, knee, progress=True)
    print(ceiling_report(c, reference, what))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
