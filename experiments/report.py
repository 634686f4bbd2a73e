"""The papers' reproduction report: every figure and number of both papers regenerated here, beside the
paper's own value, written as ``report.md`` (Markdown with its images) into one folder.

    python experiments/report.py [--out DIR] [--walk DIR] [--seg DIR] [--recognition DIR] [--no-run]

It reuses the runs it finds and runs what is missing, each into ``--out``:

- ``walk_opt/``: ``python -m hoapexp +experiment=walk_opt`` (about 9 min on 2 cores): the walk study, with
  paper 1's own segmentation (incremental CNLPCA, Tables 1-2) inline in ``walk_opt/segmentation/``;
- ``soccer_seg/``: the main job (the curve segmenter; about 30 s once the session is cached);
- ``recognition/``: ``benchmarks/bench_recognition.py --sim none --no-speed`` on the labelled real
  recordings in ``../shared/data`` (about 3 minutes; left out when the folder is not there).

``--walk``, ``--seg`` and ``--recognition`` name finished folders to use instead; ``--no-run`` writes the
report from what exists. A cold run takes about 15 minutes; a warm one (everything reused) a few seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# paper 1 (segmentation of the soccer session) and paper 2 (the optimised walk)
PAPER1 = {"precision_before": 0.88, "precision_after": 1.00, "types": 5, "n_types": 6}
PAPER2 = {"gyro_vertical_optimised": 0.3221, "gyro_vertical_original": 0.4509, "speedup": 3.0}
AXES = ("roll (x)", "pitch (y)", "yaw (z, vertical)")


def _metrics(folder: Path | None) -> dict | None:
    f = folder / "metrics.json" if folder else None
    return json.loads(f.read_text()) if f and f.is_file() else None


def _run(cmd: list[str], log: Path, ok: tuple[int, ...] = (0,)) -> None:
    print(f"running: {' '.join(cmd)}  (log: {log})", flush=True)
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, cwd=REPO)
    if r.returncode not in ok:
        tail = log.read_text().strip().splitlines()[-1:] or ["failed"]
        raise SystemExit(f"error: {' '.join(cmd[:4])} ... failed: {tail[0]} (see {log})")


def ensure_runs(out: Path, walk: Path | None, seg: Path | None, recog: Path | None, run: bool,
                shared: Path) -> tuple[Path | None, Path | None, Path | None]:
    """The three folders, run into ``out`` where they are not given and not there yet (unless not ``run``)."""
    py = sys.executable
    walk = walk or out / "walk_opt"
    seg = seg or out / "soccer_seg"
    recog = recog or out / "recognition"
    if run and _metrics(walk) is None:
        _run([py, "-m", "hoapexp", "+experiment=walk_opt", f"hydra.run.dir={walk}", "progress=false"],
             out / "walk_opt.log")
    if run and _metrics(seg) is None:
        _run([py, "-m", "hoapexp", "+experiment=soccer_seg", f"hydra.run.dir={seg}", "progress=false"],
             out / "soccer_seg.log")
    if run and not (recog / "recognition.json").is_file() and (shared / "data").is_dir():
        _run([py, str(REPO / "benchmarks" / "bench_recognition.py"), "--sim", "none", "--no-speed",
              "--shared", str(shared), "--out", str(recog)], out / "recognition.log", ok=(0, 1))  # 1: a MISS
    return (walk if _metrics(walk) else None, seg if _metrics(seg) else None,
            recog if (recog / "recognition.json").is_file() else None)


# ---------------------------------------------------------------------------------------------- writing
def _f(x, nd: int = 3) -> str:
    return "-" if x is None else f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def _img(out: Path, path: Path, alt: str) -> str:
    if not path.is_file():
        return f"*({alt}: {path.name} not in the run)*"
    return f"![{alt}]({os.path.relpath(path, out)})"


def _table(head: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    lines += ["| " + " | ".join(_f(c) for c in r) + " |" for r in rows]
    return lines + [""]


def _recognition_section(out: Path, seg_dir: Path | None, paper_seg: Path | None) -> list[str]:
    L = ["## Paper 1: recognition of the soccer session", ""]
    pm = _metrics(paper_seg)
    cm = _metrics(seg_dir)
    rows = []
    for name, m in (("paper 1's method here (incremental CNLPCA, `segmenter=cnlpca`)", pm),
                    ("the default here (curve segmenter, `soccer_seg`)", cm)):
        if m and "after_merge" in m:
            b, a = m["before_merge"], m["after_merge"]
            rows.append([name, b["precision"], a["precision"], a["recall"],
                         f"{a['types_captured']} of {a['n_types']}", a["frame_accuracy"]])
    rows.insert(0, ["paper 1", PAPER1["precision_before"], PAPER1["precision_after"], None,
                    f"{PAPER1['types']} of {PAPER1['n_types']}", None])
    L += _table(["", "cut precision before merging", "after merging", "recall after", "types found",
                 "frame accuracy"], rows)
    if pm and "after_merge" in pm:
        a = pm["after_merge"]
        L.append(f"Paper 1 found 5 of the 6 motion types with precision 0.88 before and 1.00 after "
                 f"merging; its method here finds {a['types_captured']} of {a['n_types']} with precision "
                 f"{pm['before_merge']['precision']:.2f} before and {a['precision']:.2f} after (recall "
                 f"{a['recall']:.2f}). The session is simulated here (MuJoCo, a gait generator) where "
                 "paper 1's was recorded on the robot, so its pauses and noise are not the paper's.")
        L.append("")
    for title, fig in (("Fig 5: the latent curves by abstract action and by behaviour", "latent_actions.png"),
                       ("Fig 6: distances before merging", "before_merge_distance.png"),
                       ("Fig 7: distances after merging", "distance.png"),
                       ("Fig 8: point allocation before merging", "before_merge_allocation.png"),
                       ("Fig 9: point allocation after merging", "allocation.png")):
        L += [f"**{title}** (paper 1's method here)", "", _img(out, (paper_seg or out) / fig, title), ""]
    if seg_dir:
        L += ["**The default's timeline** (found segments against the true ones)", "",
              _img(out, seg_dir / "timeline.png", "timeline"), ""]
    return L


def _ratio(a, b):
    return None if a is None or b in (None, 0) else a / b


def _regen_section(out: Path, walk: Path | None) -> list[str]:
    L = ["## Paper 1 section 5 and paper 2: the optimised walk", ""]
    m = _metrics(walk)
    if not m:
        return L + ["*(no walk_opt run)*", ""]
    base = m["baseline"]
    def row(name: str, r: dict) -> list:
        return [name, *r["gyro_rms"], r["distance_m"], "yes" if r["fell"] else "no"]

    rows = [row("original (plain replay)", base)]
    rows += [row(f"optimised: {kind}", v["final"]) for kind, v in m["optimisers"].items()]
    L += _table(["walk (1x, 20 s)", "gyro RMS roll rad/s", "pitch", "yaw (vertical)", "distance m", "fell"],
                rows)
    pv = PAPER2["gyro_vertical_optimised"] / PAPER2["gyro_vertical_original"]
    L.append(f"Paper 2: the vertical gyro's RMS of the optimised walk against the original, "
             f"{PAPER2['gyro_vertical_optimised']} against {PAPER2['gyro_vertical_original']} rad/s (a ratio "
             f"of {pv:.3f}), the other two axes lower too. Here, the ratios to the plain replay:")
    L.append("")
    rrows = []
    for kind, v in m["optimisers"].items():
        fin = v["final"]
        rrows.append([kind, *[_ratio(a, b) for a, b in zip(fin["gyro_rms"], base["gyro_rms"], strict=True)]])
    rrows.insert(0, ["paper 2", None, None, pv])
    L += _table(["", "roll ratio", "pitch ratio", "yaw (vertical) ratio"], rrows)
    L += ["The gyro rates are the simulated torso's (MuJoCo); the papers' Webots simulation and robot are "
          "not reproduced exactly; the axes are named in the robot's frame here (z vertical: paper 2's Y).",
          ""]
    # faster gaits: speed, not phase rate, is the measure
    v1 = base.get("speed_m_s")
    srows = []
    for key, entry in sorted(m.get("speedups", {}).items(), key=lambda kv: float(kv[0][1:])):
        for who, e in entry.items():
            srows.append([key, who, e.get("speed_m_s"), _ratio(e.get("speed_m_s"), v1),
                          "yes" if e.get("fell") else "no"])
    if srows:
        L += [f"Faster gaits (the cycle period divided by the factor). Speed: metres along the heading per "
              f"second of walking, up to any fall; the 1x replay walks {_f(v1)} m/s.", ""]
        L += _table(["factor", "walk", "speed m/s", "speed / 1x replay", "fell"], srows)
        best = max((r for r in srows if r[1] != "baseline" and r[4] == "no"), key=lambda r: r[3] or 0,
                   default=None)
        if best:
            L.append(f"Paper 2 reached three times the original speed with the optimised gait, where the "
                     f"original failed. Here the fastest optimised walk that stays up is {best[1]} at "
                     f"{best[0]}: {best[3]:.2f}x the 1x replay's speed.")
            L.append("")
    figs = (("Fig 10 (paper 1): the phase curve the phase optimiser visits", "phase_curve_phase.png"),
            ("Fig 9 (paper 2): the latent trajectory of the 3-D optimiser", "phase_curve_latent3d.png"),
            ("Fig 11 (paper 1): frames of the original and the optimised walks", "frames.png"),
            ("Gyro traces of the walks", "gyro_traces.png"))
    for title, fig in figs:
        L += [f"**{title}**", "", _img(out, walk / fig, title), ""]
    return L


def _beyond_section(recog: Path | None, walk: Path | None) -> list[str]:
    L = ["## Beyond the papers", ""]
    if recog:
        d = json.loads((recog / "recognition.json").read_text())
        real = [r for r in d["results"] if r["kind"] == "mocap"]
        methods = list(dict.fromkeys(m for r in real for m in r["methods"]))
        rows = []
        for meth in methods:
            vals = [r["methods"][meth] for r in real if "F1" in r["methods"].get(meth, {})]
            if vals:
                rows.append([meth, *[sum(v[k] for v in vals) / len(vals) for k in ("P", "R", "F1",
                                                                                    "frame_accuracy")]])
        L += [f"**Recognition of real human motion capture** ({len(real)} labelled recordings, "
              "`segment_mocap`; a cut inside an annotated window counts; `bench_recognition.py`):", ""]
        L += _table(["method", "precision", "recall", "F1", "frame accuracy"], rows)
    m = _metrics(walk)
    if m and len(m.get("optimisers", {})) > 1:
        base = m["baseline"]
        rows = []
        for kind, v in m["optimisers"].items():
            fin = v["final"]
            g = [_ratio(a, b) for a, b in zip(fin["gyro_rms"], base["gyro_rms"], strict=True)]
            rows.append([kind, *g, _ratio(fin["distance_m"], base["distance_m"]), fin.get("solve_ms_median")])
        L += ["**1-D phase against 3-D latent optimisation** (1x, ratios to the plain replay):", ""]
        L += _table(["optimiser", "roll", "pitch", "yaw", "distance", "solve ms a step (median)"], rows)
    return L


def write_report(out: Path, walk: Path | None, seg: Path | None, recog: Path | None) -> Path:
    paper_seg = walk / "segmentation" if walk and (walk / "segmentation" / "metrics.json").is_file() else None
    lines = ["# hoapexp: the papers reproduced", "",
             f"Written by `python experiments/report.py` on {time.strftime('%Y-%m-%d %H:%M')} from "
             f"{', '.join(str(os.path.relpath(p, out)) for p in (walk, seg, recog) if p) or 'no runs'}.", ""]
    lines += _recognition_section(out, seg, paper_seg)
    lines += _regen_section(out, walk)
    lines += _beyond_section(recog, walk)
    versions = (_metrics(walk) or _metrics(seg) or {}).get("versions")
    if versions:
        lines += ["Package versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()), ""]
    path = out / "report.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(path)  # never a half-written report
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "outputs" / "report"))
    ap.add_argument("--walk", default=None, help="a finished walk_opt run folder")
    ap.add_argument("--seg", default=None, help="a finished soccer_seg run folder")
    ap.add_argument("--recognition", default=None, help="a bench_recognition.py output folder")
    ap.add_argument("--shared", default=str(REPO.parent / "shared"))
    ap.add_argument("--no-run", action="store_true", help="use what exists, run nothing")
    a = ap.parse_args(argv)
    out = Path(a.out).absolute()
    out.mkdir(parents=True, exist_ok=True)
    walk, seg, recog = ensure_runs(out, a.walk and Path(a.walk).absolute(), a.seg and Path(a.seg).absolute(),
                                   a.recognition and Path(a.recognition).absolute(), not a.no_run,
                                   Path(a.shared))
    if not (walk or seg):
        print(f"error: no walk_opt or soccer_seg run under {out} (run without --no-run, or give --walk or "
              "--seg)", file=sys.stderr)
        return 2
    print(f"written: {write_report(out, walk, seg, recog)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
