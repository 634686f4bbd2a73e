"""What the robot's joint speed limit allows a faster replay of the walk: the joint rates a k-times replay's
servo targets ask for, against the 5 rad/s of ``robots/hoap2/README.md`` (the run rate-limits its targets
to it), per leg joint and per speed factor.

    python benchmarks/bench_gait_limits.py --run DIR [--speeds 1 1.5 2 3]

DIR: a walk_opt run folder (its config and segmentation). The replay is rebuilt as the run built it; its
targets are sampled over one cycle of the phase and differentiated, times the phase rate and the factor.
With every joint's excursion kept, a factor k is followable where k x the 1x peak rate stays under the
limit: printed is that highest factor, and per factor the share of the cycle some leg joint is over it.
"""

from __future__ import annotations

import argparse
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", required=True, help="a walk_opt run folder")
    ap.add_argument("--speeds", type=float, nargs="+", default=[1.0, 1.5, 2.0, 3.0])
    a = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_lookahead import load_replay

    _, replay, s, _ = load_replay(Path(a.run))
    names, dq = rates(replay)
    print(report(names, dq, a.speeds, float(s.max_joint_speed)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
