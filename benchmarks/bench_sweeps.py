"""A 4-job alpha sweep of paper 1's segmenter, run serially (Hydra's basic launcher) and through a local Ray
(``hydra/launcher=ray``, Ray's start included), side by side in one run: the wall times and their ratio.

    python benchmarks/bench_sweeps.py [--jobs 4] [--cpus 2] [--persistent] [--out DIR]

The presets' joblib launcher (two jobs at a time) is timed too, for reference. Each job is
``+experiment=soccer_seg segmenter=cnlpca segmenter.alpha=A baselines=[] figures=false``. The session and its
reduction (shared by every alpha) are computed, or taken from the cache, once before any sweep is timed;
each sweep then runs on a cache folder of its own holding only those two entries, so that every sweep
computes its four segmentations (none reuses another's). Target: Ray within 0.6x of the serial wall time on
2 cores. Each row splits its wall time into the seconds before the first job started (Python, Hydra's
composition, the launcher's start, the workers' imports), the jobs' span, and the seconds after the last job.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ALPHAS = (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
_STAMP = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3})\]")


JOB = ["+experiment=soccer_seg", "segmenter=cnlpca", "baselines=[]", "figures=false", "progress=false"]


def _shared_entries(out: Path) -> list[Path]:
    """One job of another alpha on the default cache: the session's and the reduction's entries it used."""
    from hoapexp.cache import default_cache_dir

    run = out / "prepare"
    subprocess.run([sys.executable, "-m", "hoapexp", *JOB, f"segmenter.alpha={ALPHAS[-1]:g}",
                    f"hydra.run.dir={run}"], check=True, capture_output=True, cwd=REPO)
    stages = {s["stage"]: s["key"] for s in json.loads((run / "metrics.json").read_text())["stages"]}
    root = default_cache_dir()
    return [root / f"{stages['session']}.npz", root / "stages" / "reduce" / f"{stages['reduce']}.pkl"]


def _cache_with(entries: list[Path], folder: Path) -> Path:
    """A cache folder holding only ``entries`` (at their places under the default cache)."""
    from hoapexp.cache import default_cache_dir

    root = default_cache_dir()
    shutil.rmtree(folder, ignore_errors=True)
    for e in entries:
        dest = folder / e.relative_to(root)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(e, dest)
    return folder


def _log_times(log: Path) -> tuple[float, float]:
    """The first and the last timestamp (epoch seconds) of a job's log."""
    stamps = [datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()
              for m in map(_STAMP.match, log.read_text().splitlines()) if m]
    return stamps[0], stamps[-1]


def _phases(out: Path, t0: float, wall: float) -> tuple[float, float, float]:
    """A sweep's seconds before its first job started, from then to its last job's end, and after."""
    spans = [_log_times(log) for log in out.glob("*/*.log")]
    first, last = min(s for s, _ in spans), max(e for _, e in spans)
    return first - t0, last - first, t0 + wall - last


def _sweep(launcher: list[str], alphas: list[float], out: Path, cache: Path) -> tuple[float, tuple]:
    cmd = [sys.executable, "-m", "hoapexp", *JOB, f"cache_dir={cache}", *launcher, f"hydra.sweep.dir={out}",
           "--multirun",
           "segmenter.alpha=" + ",".join(f"{a:g}" for a in alphas)]
    t0, epoch = time.perf_counter(), time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["?"])[-1]
        raise SystemExit(f"error: the sweep {' '.join(launcher)} failed: {last}")
    done = sum(1 for p in out.glob("*/metrics.json"))
    if done != len(alphas):
        raise SystemExit(f"error: {done} of {len(alphas)} jobs finished in {out}")
    computed = sum(s["stage"] == "segment" and s["status"] == "computed"
                   for p in out.glob("*/metrics.json") for s in json.loads(p.read_text())["stages"])
    if computed != len(alphas):
        raise SystemExit(f"error: {out} computed {computed} of {len(alphas)} segmentations (the others came "
                         "from the cache)")
    return wall, _phases(out, epoch, wall)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=4)
    ap.add_argument("--cpus", type=int, default=2, help="Ray's CPUs (the machine's cores)")
    ap.add_argument("--persistent", action="store_true",
                    help="also time the sweep on a Ray started beforehand (`ray start --head`, then "
                         "hydra.launcher.ray.init.address=auto), its start excluded")
    ap.add_argument("--out", default=str(REPO / "outputs" / "bench_sweeps" /
                                         time.strftime("%Y-%m-%d_%H-%M-%S")))
    a = ap.parse_args(argv)
    out = Path(a.out)
    alphas = list(ALPHAS[: a.jobs])
    entries = _shared_entries(out)  # the session and the reduction once, so that no sweep pays for them
    sweeps = {"serial": ["hydra/launcher=basic"],
              f"Ray, local on {a.cpus} CPUs (its start included)": [
                  "hydra/launcher=ray", f"+hydra.launcher.ray.init.num_cpus={a.cpus}",
                  "+hydra.launcher.ray.init.include_dashboard=false"],
              "joblib, 2 jobs at a time (the presets')": ["hydra/launcher=local"]}
    times = {name: _sweep(launcher, alphas, out / f"sweep{i}", _cache_with(entries, out / f"cache{i}"))
             for i, (name, launcher) in enumerate(sweeps.items())}
    if a.persistent:
        ray_cli = str(Path(sys.executable).with_name("ray"))
        t0 = time.perf_counter()
        subprocess.run([ray_cli, "start", "--head", f"--num-cpus={a.cpus}", "--include-dashboard=false"],
                       check=True, capture_output=True)
        name = f"Ray started beforehand ({time.perf_counter() - t0:.1f} s, excluded)"
        try:
            times[name] = _sweep(["hydra/launcher=ray", "+hydra.launcher.ray.init.address=auto",
                                  "+hydra.launcher.ray.init.object_store_memory=null"], alphas,
                                 out / "sweep_persistent", _cache_with(entries, out / "cache_persistent"))
        finally:
            subprocess.run([ray_cli, "stop"], capture_output=True)
    serial = times["serial"][0]
    print(f"{len(alphas)}-job alpha sweep, each job computing its segmentation:")
    print(f"  {'launcher':<46} {'wall s':>7} {'ratio':>6} {'before jobs':>12} {'jobs':>6} {'after':>6}")
    for name, (wall, (before, jobs, after)) in times.items():
        print(f"  {name:<46} {wall:7.1f} {wall / serial:6.2f} {before:12.1f} {jobs:6.1f} {after:6.1f}")
    ratio = times[next(n for n in sweeps if n.startswith("Ray, local"))][0] / serial
    verdict = "PASS" if ratio <= 0.6 else "MISS"
    print(f"  {verdict}  Ray (its start included) within 0.6x of serial: {ratio:.2f}")
    return 0 if ratio <= 0.6 else 1


if __name__ == "__main__":
    sys.exit(main())
