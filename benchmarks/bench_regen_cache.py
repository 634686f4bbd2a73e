"""The stage cache in a regeneration sweep: an eps_theta sweep of walk_opt jobs, run twice on one fresh cache
folder. The first sweep computes the session, the segmentation and the replay once and each job's plain and
exploration runs; the second, identical, reuses every one of them. Printed per job: the stages it computed
and reused, and the seconds from its start to its first optimisation step (the first walk an optimiser
drives).

    python benchmarks/bench_regen_cache.py [--eps 0.015 0.021 0.03] [--out DIR]

Each job is ``+experiment=walk_opt regen.optimisers=[phase] regen.iterations=1 regen.speedup.factors=[]
figures=false`` (the default walk, its first learning iteration only) through the presets' launcher (two
jobs at a time). Target: the second sweep's first optimisation step within 15 s of each job's start.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STAMP = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3})\]")


def _time(line: str) -> datetime | None:
    m = STAMP.match(line)
    return datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f") if m else None


def first_step_s(log: Path) -> float | None:
    """Seconds from a job's first log line to its first optimised walk's start (None: not found)."""
    lines = log.read_text().splitlines()
    start = next((t for t in map(_time, lines) if t), None)
    walk = next((_time(ln) for ln in lines if "its walk starts" in ln), None)
    return None if start is None or walk is None else (walk - start).total_seconds()


def sweep(eps: list[float], out: Path, cache: Path) -> tuple[float, list[dict]]:
    cmd = [sys.executable, "-m", "hoapexp", "+experiment=walk_opt", "regen.optimisers=[phase]",
           "regen.iterations=1", "regen.speedup.factors=[]", "figures=false", "regen.frames=false",
           "progress=false", f"cache_dir={cache}", f"hydra.sweep.dir={out}", "--multirun",
           "optimisers.phase.eps_theta=" + ",".join(f"{e:g}" for e in eps)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"error: the sweep failed: {(r.stderr.strip().splitlines() or ['?'])[-1]}")
    jobs = []
    for i in range(len(eps)):
        job = out / str(i)
        m = json.loads((job / "metrics.json").read_text())
        st = m["stages"]
        jobs.append({"eps": eps[i], "computed": [e["stage"] for e in st if e["status"] == "computed"],
                     "reused": [e["stage"] for e in st if e["status"] == "reused"],
                     "first_step_s": first_step_s(next(job.glob("*.log")))})
    return wall, jobs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--eps", type=float, nargs="+", default=[0.015, 0.021, 0.03])
    ap.add_argument("--out", default=str(REPO / "outputs" / "bench_regen_cache" /
                                         time.strftime("%Y-%m-%d_%H-%M-%S")))
    a = ap.parse_args(argv)
    out = Path(a.out)
    cache = out / "cache"
    worst = None
    for n in (1, 2):
        wall, jobs = sweep(a.eps, out / f"sweep{n}", cache)
        print(f"sweep {n}: {len(jobs)} jobs in {wall:.1f} s")
        for j in jobs:
            fs = j["first_step_s"]
            done = ", ".join(j["computed"]) or "none"
            print(f"  eps {j['eps']:g}: first optimisation step {fs:.1f} s after the start; computed "
                  f"{len(j['computed'])} stages ({done}), reused {len(j['reused'])}")
        if n == 2:
            worst = max(j["first_step_s"] for j in jobs)
            every = all(not j["computed"] for j in jobs)
            print(f"{'ok  ' if every else 'MISS'} the second sweep computes no stage")
            print(f"{'ok  ' if worst <= 15 else 'MISS'} its first optimisation step within 15 s "
                  f"(worst job {worst:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
