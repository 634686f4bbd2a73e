"""A 4-job alpha sweep of paper 1's segmenter, run serially (Hydra's basic launcher) and through a local Ray
(``hydra/launcher=ray``, Ray's start included), side by side in one run: the wall times and their ratio.

    python benchmarks/bench_sweeps.py [--jobs 4] [--cpus 2] [--out DIR]

The presets' joblib launcher (two jobs at a time) is timed too, for reference. Each job is
``+experiment=soccer_seg segmenter=cnlpca segmenter.alpha=A baselines=[] figures=false``; the
session is simulated (or taken from the cache) once before either sweep is timed. Target: Ray within 0.6x of
the serial wall time on 2 cores.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ALPHAS = (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)


def _sweep(launcher: list[str], alphas: list[float], out: Path) -> float:
    cmd = [sys.executable, "-m", "hoapexp", "+experiment=soccer_seg", "segmenter=cnlpca", "baselines=[]",
           "figures=false", "progress=false", *launcher, f"hydra.sweep.dir={out}", "--multirun",
           "segmenter.alpha=" + ",".join(f"{a:g}" for a in alphas)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["?"])[-1]
        raise SystemExit(f"error: the sweep {' '.join(launcher)} failed: {last}")
    done = sum(1 for p in out.glob("*/metrics.json"))
    if done != len(alphas):
        raise SystemExit(f"error: {done} of {len(alphas)} jobs finished in {out}")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=4)
    ap.add_argument("--cpus", type=int, default=2, help="Ray's CPUs (the machine's cores)")
    ap.add_argument("--out", default=str(REPO / "outputs" / "bench_sweeps" /
                                         time.strftime("%Y-%m-%d_%H-%M-%S")))
    a = ap.parse_args(argv)
    out = Path(a.out)
    alphas = list(ALPHAS[: a.jobs])
    # the session once, so that neither sweep pays for it
    subprocess.run([sys.executable, "-m", "hoapexp", "+experiment=soccer_data", "figures=false",
                    "progress=false", f"hydra.run.dir={out / 'session'}"], check=True, capture_output=True,
                   cwd=REPO)
    serial = _sweep(["hydra/launcher=basic"], alphas, out / "serial")
    ray = _sweep(["hydra/launcher=ray", f"+hydra.launcher.ray.init.num_cpus={a.cpus}",
                  "+hydra.launcher.ray.init.include_dashboard=false"], alphas, out / "ray")
    joblib = _sweep(["hydra/launcher=local"], alphas, out / "joblib")  # the presets' launcher, for reference
    ratio = ray / serial
    print(f"{len(alphas)}-job alpha sweep: serial {serial:.1f} s, Ray on {a.cpus} CPUs {ray:.1f} s (its "
          f"start included): ratio {ratio:.2f}; joblib, 2 jobs at a time: {joblib:.1f} s "
          f"({joblib / serial:.2f})")
    print(f"  {'PASS' if ratio <= 0.6 else 'MISS'}  Ray within 0.6x of serial")
    return 0 if ratio <= 0.6 else 1


if __name__ == "__main__":
    sys.exit(main())
