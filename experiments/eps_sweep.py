"""Study of an eps_theta sweep of walk_opt_paper (or walk_opt): eps_theta against gyro RMS, speed and falls,
1-D against 3-D.

    python -m hoapexp +experiment=walk_opt_paper --multirun optimisers.phase.eps_theta=0.008,0.017,0.03,0.05
    python experiments/eps_sweep.py outputs/multirun/<date>      # -> eps_sweep.csv, eps_sweep.png there

Each run's figures are its optimisers' last iteration beside its baseline (the baseline does not depend
on eps_theta; the runs differ in their exploration and optimised runs). ``eps_theta`` is the swept value
(``optimisers.phase.eps_theta``); ``own_eps_theta`` each optimiser's own interval width (the
latent optimiser's is ``optimisers.latent3d.eps_theta``, which this sweep leaves as it is).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402

from hoapexp.errors import HoapexpError  # noqa: E402
from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.study import collect, get, study_main, write_table  # noqa: E402

KINDS = ("baseline", "phase", "latent3d")


def _final(m: dict, kind: str) -> dict:
    return get(m, "baseline", {}) if kind == "baseline" else get(m, f"optimisers.{kind}.final", {}) or {}


def rows_of(runs) -> list[list]:
    rows = []
    for cfg, m, _ in runs:
        eps = get(cfg, "optimisers.phase.eps_theta")
        for kind in KINDS:
            f = _final(m, kind)
            if not f:
                continue
            g = f.get("gyro_rms", [None] * 3)
            own = None if kind == "baseline" else get(m, f"optimisers.{kind}.eps_theta")
            rows.append(
                [
                    eps,
                    kind,
                    own,
                    g[0],
                    g[1],
                    g[2],
                    f.get("distance_m"),
                    f.get("speed_m_s"),
                    int(bool(f.get("fell"))),
                    f.get("angmom_rms"),
                    f.get("solve_ms_median"),
                ]
            )
    return sorted(rows, key=lambda r: (r[0] is None, r[0] or 0, KINDS.index(r[1])))


HEADER = [
    "eps_theta",
    "controller",
    "own_eps_theta",
    "gyro_x",
    "gyro_y",
    "gyro_z",
    "distance_m",
    "speed_m_s",
    "fell",
    "angmom_rms",
    "solve_ms_median",
]


def collect_nested(sweep_dir: Path) -> list:
    """:func:`hoapexp.study.collect`, also finding jobs one folder deeper: an override holding a path (e.g.
    ``regen.segmentation_run=/a/b``) puts "/" into Hydra's default job sub-folder name."""
    try:
        return collect(sweep_dir)
    except HoapexpError:
        seen = {c.parent.parent for c in Path(sweep_dir).glob("**/.hydra/config.yaml")}
        runs = []
        for run in sorted(seen):
            if (run / "metrics.json").exists():
                cfg = OmegaConf.to_container(OmegaConf.load(run / ".hydra" / "config.yaml"), resolve=False)
                runs.append((cfg, json.loads((run / "metrics.json").read_text()), run))
        if not runs:
            raise
        return runs


def study(sweep_dir: Path) -> tuple[Path, Path, str]:
    runs = collect_nested(sweep_dir)
    rows = rows_of(runs)
    text = write_table(sweep_dir / "eps_sweep.csv", HEADER, rows)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for kind, mark in (("baseline", "k--"), ("phase", "o-"), ("latent3d", "s-")):
        r = [x for x in rows if x[1] == kind]
        if not r:
            continue
        eps = [x[0] for x in r]
        for i, ax_name in enumerate("xyz"):
            axes[0].plot(
                eps,
                [x[3 + i] for x in r],
                mark,
                alpha=0.4 + 0.3 * (i == 2),  # z: the vertical axis paper 2 reports
                label=f"{kind} {ax_name}" if kind != "baseline" or i == 2 else None,
            )
        axes[1].plot(eps, [x[7] for x in r], mark, label=kind)
        axes[2].plot(eps, [x[8] for x in r], mark, label=kind)
    axes[0].set_ylabel("gyro RMS (rad/s)")
    axes[1].set_ylabel("forward speed (m/s)")
    axes[2].set_ylabel("fell (1 = yes)")
    axes[2].set_ylim(-0.1, 1.1)
    for ax in axes:
        ax.set_xlabel("eps_theta (rad)")
        ax.legend(fontsize=7)
    fig.suptitle(f"eps_theta sweep, 1-D phase against 3-D latent optimiser: {sweep_dir}", fontsize=9)
    fig.tight_layout()
    png = save_figure(fig, sweep_dir / "eps_sweep.png")
    return sweep_dir / "eps_sweep.csv", png, text


def main(argv: list[str] | None = None) -> int:
    return study_main(study, __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
