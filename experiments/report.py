"""The papers' reproduction report: every figure and number of both papers regenerated here, beside the
paper's own value, each result credited to what produced it, written as ``report.md`` (Markdown with its
images) into one folder.

    python experiments/report.py [--robot NAME] [--out DIR] [--walk DIR] [--walk-paper DIR] [--walk-plain DIR]
        [--seg DIR] [--recognition DIR] [--no-run]

It reuses the runs it finds and runs what is missing, each into ``--out``:

- ``walk_opt/``: ``python -m hoapexp +experiment=walk_opt``: the walk study with the project's objective, the
  optimisers learning on top of the gyro-feedback stabiliser, the stabilised replay their peer, and the
  faster gaits; paper 1's own segmentation (incremental CNLPCA, Tables 1-2) inline in
  ``walk_opt/segmentation/``;
- ``walk_opt_paper/``: ``+experiment=walk_opt_paper`` on that segmentation: the papers' setup (a gyro-only F,
  the one-step objective, no stabiliser), with its faster gaits;
- ``walk_opt_plain/``: ``+experiment=walk_opt stabiliser=none regen.stabilise_optimisers=false`` on that
  segmentation, without faster gaits: the project's objective on the plain loop;
- ``soccer_seg/``: the main job (the curve segmenter);
- ``recognition/``: ``benchmarks/bench_recognition.py --sim none --no-speed`` on the labelled real
  recordings in ``../shared/data`` (left out when the folder is not there).

``--robot`` (``hoap2``, the papers' robot, or ``g1``) is the robot every run the report starts is given
(``robot=NAME``; the default ``--out`` is ``outputs/report`` for HOAP-2, ``outputs/report_NAME`` for another);
the papers' numbers stay HOAP-2's. ``--walk``, ``--walk-paper``, ``--walk-plain``, ``--seg`` and
``--recognition`` name finished folders to use
instead; ``--no-run`` writes the report from what exists. The wall time of each run the report starts is
measured and kept in ``run_times.json``; the report states it. A figure a run lacks reads "not in this run".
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
PAPER1 = {"precision_before": 0.88, "precision_after": 1.00, "types": 5, "n_types": 6, "missed": ["kick"]}
PAPER2 = {"gyro_vertical_optimised": 0.3221, "gyro_vertical_original": 0.4509, "speedup": 3.0}
MISSING = "not in this run"
#: what produced each walk of a study's metrics.json (the keys of ``speedups.x<k>``)
PRODUCERS = {"baseline": "the plain replay (no feedback, no learning)",
             "stabilised": "the stabilised replay: the gyro-feedback stabiliser, a peer (no learning)",
             "phase": "the phase optimiser (1-D, theta per step)",
             "latent3d": "the latent optimiser (3-D: z per step; at a faster gait with a new cycle, the "
                         "better of its cycle's walk and its step-by-step walk)",
             "cycle": "the latent optimiser's new cycle at this gait (the cycle search, no step-by-step NLP)",
             "latent3d_steps": "the latent optimiser's step-by-step NLP around its new cycle"}


# ---------------------------------------------------------------------------------------------- reading
def _metrics(folder: Path | None) -> dict | None:
    f = folder / "metrics.json" if folder else None
    return json.loads(f.read_text()) if f and f.is_file() else None


def get(d, path: str, default=None):
    """The value at the dotted ``path`` of ``d`` (nested dicts), ``default`` where any part is missing."""
    for part in path.split("."):
        if not isinstance(d, dict) or part not in d:
            return default
        d = d[part]
    return d


def _run(cmd: list[str], log: Path, ok: tuple[int, ...] = (0,)) -> float:
    """Run ``cmd`` with its output in ``log``; its wall time in seconds."""
    print(f"running: {' '.join(cmd)}  (log: {log})", flush=True)
    t0 = time.perf_counter()
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, cwd=REPO)
    if r.returncode not in ok:
        tail = log.read_text().strip().splitlines()[-1:] or ["failed"]
        raise SystemExit(f"error: {' '.join(cmd[:4])} ... failed: {tail[0]} (see {log})")
    return time.perf_counter() - t0


def _times(out: Path) -> dict[str, float]:
    f = out / "run_times.json"
    return json.loads(f.read_text()) if f.is_file() else {}


def ensure_runs(out: Path, given: dict[str, Path | None], run: bool, shared: Path, robot: str = "hoap2"
                ) -> dict[str, Path | None]:
    """The folders by name (walk, walk_paper, walk_plain, seg, recog), run into ``out`` on ``robot`` where
    they are not given and not there yet (unless not ``run``); the wall time of each run made is added to
    ``run_times.json``."""
    py = sys.executable
    d = {"walk": out / "walk_opt", "walk_paper": out / "walk_opt_paper", "walk_plain": out / "walk_opt_plain",
         "seg": out / "soccer_seg", "recog": out / "recognition"}
    d.update({k: v for k, v in given.items() if v is not None})
    times = _times(out)

    def hoapexp(name: str, *args: str) -> None:
        if run and _metrics(d[name]) is None:
            times[name] = _run([py, "-m", "hoapexp", f"robot={robot}", *args, f"hydra.run.dir={d[name]}",
                                "progress=false"], out / f"{d[name].name}.log")

    hoapexp("walk", "+experiment=walk_opt")
    seg_run = d["walk"] / "segmentation"
    on_seg = [f"regen.segmentation_run={seg_run}"] if (seg_run / "metrics.json").is_file() else []
    hoapexp("walk_paper", "+experiment=walk_opt_paper", *on_seg)
    hoapexp("walk_plain", "+experiment=walk_opt", "stabiliser=none", "regen.stabilise_optimisers=false",
            "regen.speedup.factors=[]", *on_seg)
    hoapexp("seg", "+experiment=soccer_seg")
    if run and not (d["recog"] / "recognition.json").is_file() and (shared / "data").is_dir():
        times["recog"] = _run([py, str(REPO / "benchmarks" / "bench_recognition.py"), "--sim", "none",
                               "--no-speed", "--shared", str(shared), "--out", str(d["recog"])],
                              out / "recognition.log", ok=(0, 1))  # 1: a target MISS
    if times:
        (out / "run_times.json").write_text(json.dumps(times, indent=1))
    found = {k: v if _metrics(v) else None for k, v in d.items() if k != "recog"}
    found["recog"] = d["recog"] if (d["recog"] / "recognition.json").is_file() else None
    return found


# ---------------------------------------------------------------------------------------------- writing
def _f(x, nd: int = 3) -> str:
    if x is None:
        return MISSING
    return f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def _img(out: Path, path: Path, alt: str) -> str:
    if not path.is_file():
        return f"*({alt}: {path.name} {MISSING})*"
    return f"![{alt}]({os.path.relpath(path, out)})"


def _table(head: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    lines += ["| " + " | ".join(_f(c) for c in r) + " |" for r in rows]
    return lines + [""]


def _ratio(a, b):
    return None if a is None or b in (None, 0) else a / b


def _missing_types(ev: dict) -> list[str]:
    captured = set(ev.get("captured") or [])
    return [n for n in ev.get("label_names") or [] if n not in captured]


def _recognition_section(out: Path, seg_dir: Path | None, paper_seg: Path | None) -> list[str]:
    L = ["## Paper 1: recognition of the soccer session", ""]
    pm = _metrics(paper_seg)
    cm = _metrics(seg_dir)
    rows = [["paper 1", PAPER1["precision_before"], PAPER1["precision_after"], "-",
             f"{PAPER1['types']} of {PAPER1['n_types']}", ", ".join(PAPER1["missed"]), "-"]]
    for name, m in (("paper 1's method here (incremental CNLPCA, `segmenter=cnlpca`)", pm),
                    ("the default here (curve segmenter, `soccer_seg`)", cm)):
        a, b = get(m, "after_merge"), get(m, "before_merge")
        if a is None:
            rows.append([name, None, None, None, None, None, None])
            continue
        rows.append([name, get(b, "precision"), a.get("precision"), a.get("recall"),
                     f"{a.get('types_captured')} of {a.get('n_types')}",
                     ", ".join(_missing_types(a)) or "none", a.get("frame_accuracy")])
    L += _table(["", "cut precision before merging", "after merging", "recall after", "types found",
                 "types missed", "frame accuracy"], rows)
    L.append("Paper 1 found 5 of the 6 motion types of its recording, missing the kick, with cut precision "
             "0.88 before and 1.00 after merging.")
    for name, m in (("Its method here", pm), ("The default here", cm)):
        a = get(m, "after_merge")
        if a is not None:
            missed = _missing_types(a)
            kick = "kick" in (a.get("label_names") or [])
            L.append(f"{name} finds {a.get('types_captured')} of {a.get('n_types')}"
                     + (f" (missing: {', '.join(missed)})" if missed else ", the kick among them" if kick
                        else "") + ".")
    b = get(cm, "before_merge")
    if b is not None:
        L.append(f"The default's segments before merging score {_f(b.get('precision'), 2)} / "
                 f"{_f(b.get('recall'), 2)}: each change of behaviour passes through a transition that is a "
                 "segment of its own until merging shares it between its neighbours, so its two cuts sit "
                 f"either side of the labelled cut, {_f(b.get('cut_offset_s'), 2)} s from it on average "
                 f"(tolerance {_f(b.get('tolerance_s'), 2)} s).")
    L += ["The session is simulated here (MuJoCo, a gait generator) where paper 1's was recorded on the "
          "robot, so its pauses and noise are not the paper's.", ""]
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


def _walk_row(name: str, producer: str, w: dict | None, base: dict | None) -> list:
    g = get(w, "gyro_rms") or [None] * 3
    gb = get(base, "gyro_rms") or [None] * 3
    fell = get(w, "fell")
    return [name, producer, *g, *[_ratio(a, b) for a, b in zip(g, gb, strict=True)],
            get(w, "distance_ratio", _ratio(get(w, "distance_m"), get(base, "distance_m"))),
            None if fell is None else "yes" if fell else "no"]


def _on(m: dict | None) -> str:
    """Where a study's optimisers learned: on the stabiliser or on the plain loop."""
    return "on the stabiliser" if get(m, "stabilised.under_optimisers") else "on the plain loop"


def ledger_rows(runs: dict[str, dict | None]) -> tuple[list[list], dict]:
    """The 1x ledger: one row per walk (the plain replay, the stabilised replay, each optimiser in each
    setup), each named for what produced it; and the same walks by key for the sentences."""
    walk, paper, plain = runs.get("walk"), runs.get("walk_paper"), runs.get("walk_plain")
    base = get(walk, "baseline") or get(paper, "baseline") or get(plain, "baseline")
    rows = [_walk_row("plain replay", PRODUCERS["baseline"], base, base),
            _walk_row("stabilised replay", PRODUCERS["stabilised"], get(walk, "stabilised"), base)]
    walks = {"plain": base, "stabilised": get(walk, "stabilised")}
    for key, m, setup in (("paper", paper, "the papers' setup: gyro-only F, one-step objective"),
                          ("plain", plain, "the project's objective"),
                          ("walk", walk, "the project's objective")):
        for kind in ("phase", "latent3d"):
            w = get(m, f"optimisers.{kind}.final")
            where = _on(m) if m is not None else \
                "on the stabiliser" if key == "walk" else "on the plain loop"
            rows.append(_walk_row(f"{kind}, {where}", f"{PRODUCERS[kind]}, {setup}", w, base))
            walks[f"{kind}:{key}"] = w
    return rows, walks


def _yaw(w: dict | None, base: dict | None):
    return _ratio((get(w, "gyro_rms") or [None] * 3)[2], (get(base, "gyro_rms") or [None] * 3)[2])


def _credit(walks: dict) -> list[str]:
    """Sentences that credit the yaw reduction to what produced it."""
    base, stab = walks["plain"], walks["stabilised"]
    pv = PAPER2["gyro_vertical_optimised"] / PAPER2["gyro_vertical_original"]
    s = _yaw(stab, base)
    L = []
    if s is None:
        L.append(f"The stabilised replay is {MISSING}: the share of the stabiliser cannot be told apart.")
    else:
        L.append(f"The gyro-feedback stabiliser alone, with no learning, brings the vertical gyro to {s:.3f} "
                 f"of the plain replay's (paper 2's optimiser: {pv:.3f}).")
    for kind in ("phase", "latent3d"):
        on = _yaw(walks.get(f"{kind}:walk"), base)
        if on is not None and s is not None:
            L.append(f"The {kind} optimiser learning on top of the stabiliser reaches {on:.3f}: of its "
                     f"{1 - on:.3f} below the plain replay, {1 - s:.3f} is the stabiliser's and {s - on:.3f} "
                     "the optimiser's.")
        for key, setup in (("paper", "in the papers' setup"), ("plain", "with the project's objective")):
            r = _yaw(walks.get(f"{kind}:{key}"), base)
            if r is not None:
                verdict = "steadier than" if r < 1 else "not steadier than"
                L.append(f"On the plain loop {setup} the {kind} optimiser reaches {r:.3f}: {verdict} the "
                         "plain replay on the vertical axis.")
    return L


def _regen_section(out: Path, runs: dict[str, dict | None], walk_dir: Path | None) -> list[str]:
    L = ["## Paper 1 section 5 and paper 2: the optimised walk", ""]
    if not any(runs.get(k) for k in ("walk", "walk_paper", "walk_plain")):
        return L + [f"*(the walk study is {MISSING})*", ""]
    rows, walks = ledger_rows(runs)
    pv = PAPER2["gyro_vertical_optimised"] / PAPER2["gyro_vertical_original"]
    rows.append(["paper 2, original", "its plain replay", "-", "-", PAPER2["gyro_vertical_original"], "-",
                 "-", 1.0, "-", "-"])
    rows.append(["paper 2, optimised", "its phase optimiser on the plain loop", "-", "-",
                 PAPER2["gyro_vertical_optimised"], "-", "-", pv, "-", "-"])
    L += ["**The 1x ledger** (20 s of walking; gyro RMS in rad/s and its ratio to the plain replay's; "
          "distance along the plain replay's direction of travel over its own):", ""]
    L += _table(["walk", "what produced it", "roll", "pitch", "yaw (vertical)", "roll ratio", "pitch ratio",
                 "yaw ratio", "distance ratio", "fell"], rows)
    L += _credit(walks) + [""]
    L += ["The gyro rates are the simulated torso's (MuJoCo); the papers' Webots simulation and robot are "
          "not reproduced exactly; the axes are named in the robot's frame here (z vertical: paper 2's Y); "
          "paper 2 gives the vertical axis only (-).", ""]
    L += _speed_section(runs)
    if walk_dir:
        figs = (("Fig 10 (paper 1): the phase curve the phase optimiser visits", "phase_curve_phase.png"),
                ("Fig 9 (paper 2): the latent trajectory of the 3-D optimiser", "phase_curve_latent3d.png"),
                ("Fig 11 (paper 1): frames of the plain replay and the optimised walks", "frames.png"),
                ("Gyro traces of the plain replay and the optimised walks", "gyro_traces.png"))
        L.append(f"The figures are those of `walk_opt` (the optimisers {_on(runs.get('walk'))}).")
        L.append("")
        for title, fig in figs:
            L += [f"**{title}**", "", _img(out, walk_dir / fig, title), ""]
    return L


def _speed_section(runs: dict[str, dict | None]) -> list[str]:
    srows = []
    for key, run, setup in (("walk", "walk_opt", "the project's objective"),
                            ("walk_paper", "walk_opt_paper", "the papers' setup")):
        m = runs.get(key)
        for factor, entry in sorted((get(m, "speedups") or {}).items(), key=lambda kv: float(kv[0][1:])):
            for who, e in entry.items():
                what = PRODUCERS.get(who, who)
                if who in ("phase", "latent3d"):
                    what = f"{what}, {_on(m)}, {setup}"
                fell = get(e, "fell")
                srows.append([factor, run, who, what, get(e, "speed_m_s"), get(e, "speed_ratio"),
                              None if fell is None else "yes" if fell else "no"])
    if not srows:
        return [f"Faster gaits: {MISSING}.", ""]
    L = ["**Faster gaits** (the cycle period divided by the factor). `speed m/s`: metres along the walk's "
         "own start heading a second of walking, up to any fall; `speed / 1x replay`: `speed_ratio`, the "
         "speed along the 1x plain replay's direction of travel over the 1x plain replay's (the figure the "
         "walk study's log prints as `x 1x speed`; the two differ where a walk turns away).", ""]
    L += _table(["factor", "run", "walk", "what produced it", "speed m/s", "speed / 1x replay", "fell"],
                srows)

    def best(names: tuple[str, ...]):
        up = [r for r in srows if r[2] in names and r[6] == "no" and r[5] is not None]
        return max(up, key=lambda r: r[5], default=None)

    L.append(f"Paper 2 reached {PAPER2['speedup']:g} times the original speed with its optimised gait, where "
             "the original failed.")
    opt = best(("phase", "latent3d"))
    L.append(f"Here the fastest optimised walk that stays up is {opt[3]} at {opt[0]}: {opt[5]:.2f}x the 1x "
             "replay's speed." if opt else
             f"Here an optimised walk that stays up at a faster gait is {MISSING}.")
    # the latent optimiser's own walks at a faster gait (its cycle's, its step-by-step one) are not peers
    top = best(tuple({r[2] for r in srows} - {"cycle", "latent3d_steps"}))
    if top and top is not opt:
        L.append(f"The fastest walk of all is {top[3]} at {top[0]}: {top[5]:.2f}x; it is not an optimiser's.")
    return L + [""]


def _beyond_section(recog: Path | None, runs: dict[str, dict | None]) -> list[str]:
    L = ["## Beyond the papers", ""]
    if recog:
        d = json.loads((recog / "recognition.json").read_text())
        real = [r for r in d.get("results", []) if r.get("kind") == "mocap"]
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
        targets = [(t, ok) for t, ok in d.get("targets") or [] if str(t).startswith("real")]
        if targets:
            L += ["Its targets on the real recordings:", ""]
            L += _table(["target", "result"], [[t, "PASS" if ok else "MISS"] for t, ok in targets])
        else:
            L += [f"Its targets: {MISSING}.", ""]
    else:
        L += [f"**Recognition of real human motion capture**: {MISSING}.", ""]
    m = runs.get("walk")
    kinds = list(get(m, "optimisers") or {})
    if kinds:
        base = get(m, "baseline")
        rows = []
        for kind in kinds:
            fin = get(m, f"optimisers.{kind}.final")
            g = [_ratio(a, b) for a, b in zip(get(fin, "gyro_rms") or [None] * 3, get(base, "gyro_rms")
                                              or [None] * 3, strict=True)]
            rows.append([kind, *g, get(fin, "distance_ratio"), get(fin, "solve_ms_median")])
        L += [f"**1-D phase against 3-D latent optimisation** (`walk_opt`: the optimisers {_on(m)}; 1x, "
              "ratios to the plain replay):", ""]
        L += _table(["optimiser", "roll", "pitch", "yaw", "distance", "solve ms a step (median)"], rows)
    return L


def _run_time(out: Path, used: dict[str, Path | None]) -> list[str]:
    times = _times(out)
    made = [f"{used[k].name} {times[k] / 60:.1f} min" for k in used if k in times and used[k] is not None]
    if not made:
        return ["Run time: every run was reused (none was made for this report).", ""]
    total = sum(times[k] for k in used if k in times and used[k] is not None)
    return [f"Run time, measured when the report made its runs (wall clock): {', '.join(made)}; "
            f"{total / 60:.1f} min in all.", ""]


def write_report(out: Path, used: dict[str, Path | None], robot: str = "hoap2") -> Path:
    walk = used.get("walk")
    runs = {k: _metrics(used.get(k)) for k in ("walk", "walk_paper", "walk_plain", "seg")}
    paper_seg = walk / "segmentation" if walk and (walk / "segmentation" / "metrics.json").is_file() else None
    names = ", ".join(str(os.path.relpath(p, out)) for p in used.values() if p) or "no runs"
    title = "# hoapexp: the papers reproduced" + ("" if robot == "hoap2" else
                                                   f" on {robot} (the papers' numbers: HOAP-2's)")
    lines = [title, "",
             f"Written by `python experiments/report.py` on {time.strftime('%Y-%m-%d %H:%M')} from {names}.",
             ""]
    lines += _run_time(out, used)
    lines += _recognition_section(out, used.get("seg"), paper_seg)
    lines += _regen_section(out, runs, walk)
    lines += _beyond_section(used.get("recog"), runs)
    versions = (runs.get("walk") or runs.get("walk_paper") or runs.get("seg") or {}).get("versions")
    if versions:
        lines += ["Package versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()), ""]
    path = out / "report.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(path)  # never a half-written report
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="hoap2", help="the robot of every run the report starts")
    ap.add_argument("--out", default=None, help="default: outputs/report (HOAP-2), outputs/report_ROBOT")
    ap.add_argument("--walk", default=None, help="a finished walk_opt run folder")
    ap.add_argument("--walk-paper", default=None, help="a finished walk_opt_paper run folder")
    ap.add_argument("--walk-plain", default=None, help="a finished walk_opt run without the stabiliser")
    ap.add_argument("--seg", default=None, help="a finished soccer_seg run folder")
    ap.add_argument("--recognition", default=None, help="a bench_recognition.py output folder")
    ap.add_argument("--shared", default=str(REPO.parent / "shared"))
    ap.add_argument("--no-run", action="store_true", help="use what exists, run nothing")
    a = ap.parse_args(argv)
    from hoapexp.errors import ConfigError
    from hoapexp.robot.registry import get_robot

    try:
        get_robot(a.robot)
    except ConfigError as exc:
        ap.error(f"--robot {a.robot}: {exc}")
    default = REPO / "outputs" / ("report" if a.robot == "hoap2" else f"report_{a.robot}")
    out = Path(a.out or default).absolute()
    out.mkdir(parents=True, exist_ok=True)
    given = {"walk": a.walk, "walk_paper": a.walk_paper, "walk_plain": a.walk_plain, "seg": a.seg,
             "recog": a.recognition}
    used = ensure_runs(out, {k: v and Path(v).absolute() for k, v in given.items()}, not a.no_run,
                       Path(a.shared), a.robot)
    if not any(used[k] for k in ("walk", "walk_paper", "walk_plain", "seg")):
        print(f"error: no walk_opt, walk_opt_paper or soccer_seg run under {out} (run without --no-run, or "
              "give --walk, --walk-paper or --seg)", file=sys.stderr)
        return 2
    print(f"written: {write_report(out, used, a.robot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
