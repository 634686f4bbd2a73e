"""Recognition benchmark: every labelled recording in ../shared/data and simulated sessions, the default
segmentation of each kind of data against its peers, on the latent and on the channels, per group of
recordings, with the targets checked and the speed measured.

    python benchmarks/bench_recognition.py [--shared DIR] [--sim full|small|none] [--jobs 2]
        [--claspy-python PATH] [--out DIR] [--no-speed] [--no-crops] [--compare]

Each recording is segmented with its kind's one default config, composed from the presets exactly as a
run gets it: human motion capture with ``+experiment=segment_mocap``, robot sessions with
``+experiment=soccer_seg``. The groups, as the literature reports them: the 4-channel CMU 86 protocol of
AutoPlait and Time2State (trials 02, 03, 07, 08: the x rotations of both humeri and femurs), CMU 86_01
with all its channels (the AMC less the root), the mocap6 routines 13_29, 13_30, 13_31, the sub-recordings
(each of those eight from and to other points: its first three quarters, its last three, the middle three,
each half; other first and last behaviours, lengths and period estimates, the same labels), and the simulated
sessions (three orders, cycles of 0.5, 0.6 and 0.7 s, joint noise 0, 0.003 and 0.01 rad; ``--sim small``
keeps the default order at each cycle and noise).

The peers. On the same latent sequence as the default: the default before merging, paper 1's incremental
CNLPCA (``cnlpca``, Tables 1-2) before and after merging, Barbic et al.'s PCA, PPCA and GMM segmenters,
ruptures' KernelCPD (the config's penalty) and, given ``--claspy-python`` (a Python with claspy 0.2.8,
whose pins conflict with the project's), ClaSP (``benchmarks/claspy_peer.py``). On the channels (the
preset's channels z-scored, ``benchmarks/channel_peers.py``), as their own users run them, each with one
setting for every recording: ruptures' KernelCPD (rbf, pen 10, 30 Hz), hmmlearn's GaussianHMM (states by
BIC; its states are its actions) and, given ``--claspy-python``, ClaSP (multivariate, on every channel).

Scores (:func:`hoapexp.evaluate.metrics.evaluate_segmentation`): cut precision and recall within 0.5 s,
one to one, where a cut inside the annotators' transition window (``cmu/aca_windows.csv``) counts too; their
F1; frame accuracy under the Hungarian matching; ARI; the behaviours found as actions of their own. A
peer without actions has each segment its own action. Printed, per group: the default on each recording,
each method's mean P, R, F1, frame accuracy and ARI; then the targets with PASS or MISS per group, and the
speed: a 5,000-frame 120 Hz trial (86_01 continued by its own start) through segment_mocap, the default
session through soccer_seg (peers and figures left out), and the time of 4T against T frames (86_02
four-channel). Written to ``--out``: ``recognition.json``, ``recognition.csv`` and ``recognition.png``.
ClaSP runs on the whole recordings only (not on the sub-recordings).

``--compare`` runs only the curve segmenter, its default config against each of its alternatives
(:data:`ALTERNATIVES`: local time scales, the mixture threshold, placement by the passage, all three), on the
same latent, and prints each group's means.

The data: mocap.cs.cmu.edu, created with funding from NSF EIA-0196217; mocap6 by Fox, Hughes, Sudderth and
Jordan (2014).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))  # channel_peers.py beside this script
ORDERS = {
    "A": ["walk", "turn_right", "turn_left", "walk", "side_step_right", "side_step_left", "kick"],
    "B": ["side_step_left", "walk", "kick", "turn_left", "walk", "turn_right", "side_step_right"],
    "C": ["kick", "side_step_right", "walk", "turn_left", "side_step_left", "walk", "turn_right"],
}
PERIODS = (0.5, 0.6, 0.7)
NOISES = (0.0, 0.003, 0.01)
PEERS = ("barbic_pca", "barbic_ppca", "barbic_gmm", "kernel_cpd")
CHANNEL_PEERS = ("kernel_cpd_channels", "hmm_channels")
METHODS = ("default", "default_before", "cnlpca", "cnlpca_before", *PEERS, "claspy", *CHANNEL_PEERS,
           "claspy_channels")
ON = {m: "channels" if m.endswith("_channels") else "latent" for m in METHODS}
SHORT = {"default_before": "before", "cnlpca_before": "cnlpca bef", "barbic_pca": "pca",
         "barbic_ppca": "ppca", "barbic_gmm": "gmm", "kernel_cpd": "kcpd", "claspy": "clasp",
         "kernel_cpd_channels": "kcpd ch", "hmm_channels": "hmm ch", "claspy_channels": "clasp ch"}
G4, GAMC, GM6, GSIM = "CMU 86, 4 channels", "CMU 86_01, all channels", "mocap6", "simulated sessions"
GCROP = "sub-recordings"
GROUPS = (G4, GAMC, GM6, GCROP, GSIM)
#: the sub-recordings: each real recording from and to these fractions of its length
CROPS = ((0.0, 0.75), (0.25, 1.0), (0.125, 0.875), (0.0, 0.5), (0.5, 1.0))
#: the curve segmenter's alternatives that --compare runs beside the default (conf/segmenter/curves.yaml)
ALTERNATIVES = ({"time_scales": "local"}, {"same_behaviour": "mixture"}, {"placement": "passage"},
                {"time_scales": "local", "same_behaviour": "mixture", "placement": "passage"})


# ---------------------------------------------------------------------------------------------- cases
def real_cases(shared: Path) -> list[dict]:
    cmu, m6 = shared / "data" / "cmu", shared / "data" / "mocap6"
    out = [{"name": "cmu 86_01", "path": cmu / "86_01.amc", "labels": cmu / "86_01.labels.csv",
            "windows": cmu / "aca_windows.csv", "group": GAMC}]
    out += [{"name": f"cmu4 86_{t}", "path": cmu / "4ch" / f"86_{t}.csv", "group": G4,
             "labels": cmu / "4ch" / f"86_{t}.labels.csv", "windows": cmu / "aca_windows.csv"}
            for t in ("02", "03", "07", "08")]
    out += [{"name": f"mocap6 13_{t}", "path": m6 / f"13_{t}.csv", "labels": m6 / f"13_{t}.labels.csv",
             "windows": None, "group": GM6} for t in ("29", "30", "31")]
    for c in out:
        c["kind"] = "mocap"
    return [c for c in out if Path(c["path"]).exists()]


def crop_cases(real: list[dict]) -> list[dict]:
    """Each real recording cut to the fractions of :data:`CROPS`: recordings whose first and last
    behaviours, lengths and period estimates the benchmark's other groups do not set."""
    return [{**c, "name": f"{c['name']} [{a:g}-{b:g}]", "crop": (a, b), "group": GCROP}
            for c in real for a, b in CROPS]


def sim_cases(which: str) -> list[dict]:
    if which == "none":
        return []
    orders = "ABC" if which == "full" else "A"
    return [{"name": f"sim {o} {p:.1f}s {n:g}", "order": o, "period": p, "noise": n, "kind": "robot",
             "group": GSIM}
            for o in orders for p in PERIODS for n in NOISES]


def _load(case: dict):
    from hoapexp.data.files import FileSource
    from hoapexp.data.soccer import SoccerSession

    if case["kind"] == "robot":
        return SoccerSession(behaviours=ORDERS[case["order"]], step_period=case["period"],
                             noise_std=case["noise"], progress=False).load()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = FileSource(str(case["path"]), rate_hz=120.0, labels=str(case["labels"]),
                         windows=str(case["windows"]) if case["windows"] else None).load()
    if case.get("crop"):
        a, b = case["crop"]
        rec = rec.slice(int(a * rec.n_samples), int(b * rec.n_samples))
    return rec


def _config(kind: str):
    from hoapexp.config_check import compose

    preset = "segment_mocap" if kind == "mocap" else "soccer_seg"
    over = ["data.path=unused"] if kind == "mocap" else []
    # paper 1's segmenter as a peer beside the preset's four (peers.cnlpca)
    return compose([f"+experiment={preset}", "progress=false", "+segmenter@peers.cnlpca=cnlpca", *over])


# ---------------------------------------------------------------------------------------------- one case
def _segment(cfg, rec):
    """The preset's preprocessing, reducer and segmenter on ``rec``: (X the channels, Z, fitted segmenter,
    runtime arguments, seconds)."""
    import torch

    from hoapexp.robot.registry import get_robot
    from hoapexp.tasks.segment import make_component, preprocess

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # the constant-channel notes of CMU files, once per recording
        warnings.simplefilter("ignore")
        _, X = preprocess(cfg, rec, list(get_robot("hoap2").motion_joints))
    runtime = {"rate_hz": rec.rate_hz, "seed": int(cfg.seed), "progress": False}
    Z = np.asarray(make_component("reducer", cfg.reducer, **runtime).fit(X).transform(X), float)
    seg = make_component("segmenter", cfg.segmenter, **runtime).fit(Z)
    return X, Z, seg, runtime, time.perf_counter() - t0


def _score(segments, rec) -> dict:
    from hoapexp.evaluate.metrics import evaluate_segmentation, frame_actions

    ev = evaluate_segmentation(segments, rec.labels, rec.label_names, rec.rate_hz, 0.5, windows=rec.windows)
    keep = ("precision", "recall", "precision_window", "recall_window", "f1_window", "frame_accuracy", "ari",
            "types_captured", "n_types", "n_cuts", "n_true_cuts", "cuts", "true_cuts")
    out = {k: ev[k] for k in keep}
    out["P"], out["R"], out["F1"] = ev["precision_window"], ev["recall_window"], ev["f1_window"]
    # repeats merged: every labelled behaviour whose stretches all fall mostly in one action
    runs = rec.segments_from_labels()
    act = frame_actions(segments, len(rec.labels))
    by_label: dict[int, set] = {}
    for a, b, lab in runs:
        if lab >= 0:
            by_label.setdefault(lab, set()).add(int(np.bincount(act[a:b]).argmax()))
    repeated = [lab for lab in by_label if sum(1 for _, _, x in runs if x == lab) > 1]
    out["repeats_merged"] = all(len(by_label[lab]) == 1 for lab in repeated) if repeated else None
    return out


def _claspy(python: str, Z: np.ndarray, rate_hz: float) -> dict | str:
    """ClaSP on ``Z``, given every (rate / 15 Hz)-th sample: {"cuts": frames, "claspy": its version}; or
    its last error line."""
    step = max(1, int(round(rate_hz / 15)))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "z.npy"
        np.save(path, Z)
        r = subprocess.run([python, str(REPO / "benchmarks" / "claspy_peer.py"), str(path), str(step)],
                           capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        return (r.stderr.strip().splitlines() or ["failed"])[-1]
    return json.loads(r.stdout.strip().splitlines()[-1])


def _error(exc: Exception) -> dict:
    return {"error": f"{type(exc).__name__}: {exc}".splitlines()[0]}


def _channel_peers(X: np.ndarray, rec, seed: int, claspy_python: str | None) -> dict:
    """The peers on the z-scored channels: {method: scores}."""
    import channel_peers as cp

    from hoapexp.segment.base import Segment, from_bkps

    out: dict = {}
    t0 = time.perf_counter()
    try:
        cuts = cp.kernel_cpd(X, rec.rate_hz)
        out["kernel_cpd_channels"] = {**_score(from_bkps(cuts + [rec.n_samples]), rec),
                                      "seconds": time.perf_counter() - t0}
    except Exception as exc:  # a peer that cannot segment this recording scores nothing
        out["kernel_cpd_channels"] = _error(exc)
    t0 = time.perf_counter()
    try:
        h = cp.hmm(X, rec.rate_hz, seed=seed)
        segs = [Segment(a, b, k) for a, b, k in h["segments"]]
        out["hmm_channels"] = {**_score(segs, rec), "seconds": time.perf_counter() - t0,
                               "n_states": h["n_states"], "bic": h["bic"]}
    except Exception as exc:
        out["hmm_channels"] = _error(exc)
    if claspy_python:
        t0 = time.perf_counter()
        c = _claspy(claspy_python, cp.channels_z(X), rec.rate_hz)
        out["claspy_channels"] = {"error": c} if isinstance(c, str) else {
            **_score(from_bkps(c["cuts"] + [rec.n_samples]), rec), "seconds": time.perf_counter() - t0,
            "version": c["claspy"]}
    return out


def run_case(case: dict, claspy_python: str | None) -> dict:
    """Every method on one recording: {method: scores}, plus the default's estimates and margins."""
    from hoapexp.evaluate.metrics import behaviour_margins
    from hoapexp.segment.base import from_bkps
    from hoapexp.tasks.segment import make_component

    rec = _load(case)
    cfg = _config(case["kind"])
    X, Z, seg, runtime, secs = _segment(cfg, rec)
    res: dict = {"name": case["name"], "kind": case["kind"], "group": case["group"], "frames": rec.n_samples,
                 "channels": int(X.shape[1]), "estimates": seg.estimates_, "methods": {}}
    res["methods"]["default"] = {**_score(seg.segments_, rec), "seconds": secs,
                                 "kinds": [seg.kinds_[s.action] for s in seg.segments_]}
    res["methods"]["default_before"] = _score(seg.segments_before_merge_, rec)
    res["margins"] = behaviour_margins(seg.segment_distances(), seg.segments_, rec.labels)
    for name in ("cnlpca", *PEERS):
        t0 = time.perf_counter()
        try:
            b = make_component(f"peers.{name}", cfg.peers[name], **runtime).fit(Z)
        except Exception as exc:  # a peer that cannot segment this recording scores nothing
            res["methods"][name] = _error(exc)
            continue
        res["methods"][name] = {**_score(b.segments_, rec), "seconds": time.perf_counter() - t0}
        if name == "cnlpca":
            res["methods"]["cnlpca_before"] = _score(b.segments_before_merge_, rec)
    if claspy_python:
        t0 = time.perf_counter()
        c = _claspy(claspy_python, Z, rec.rate_hz)
        if isinstance(c, str):
            res["methods"]["claspy"] = {"error": c}
        else:
            res["methods"]["claspy"] = {**_score(from_bkps(c["cuts"] + [rec.n_samples]), rec),
                                        "seconds": time.perf_counter() - t0, "version": c["claspy"]}
    res["methods"].update(_channel_peers(X, rec, int(cfg.seed), claspy_python))
    return res


# ---------------------------------------------------------------------------------------------- speed
def speed(shared: Path) -> dict:
    """Seconds of the default pipelines (load to evaluation, one core) and the 4T / T ratio."""
    from hoapexp.data.files import FileSource
    from hoapexp.data.soccer import SoccerSession

    cmu = shared / "data" / "cmu"
    out: dict = {}
    # a 5,000-frame, 120 Hz, 62-channel trial: 86_01 continued by its own first frames
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = FileSource(str(cmu / "86_01.amc"), labels=str(cmu / "86_01.labels.csv")).load()
    extra = rec.slice(0, 5000 - rec.n_samples)
    rec5 = replace(rec, q=np.concatenate([rec.q, extra.q]), t=np.arange(5000) / rec.rate_hz,
                   labels=np.concatenate([rec.labels, extra.labels]), base_pos=None, base_quat=None)
    _, _, seg, _, _ = _segment(_config("mocap"), rec5)
    _score(seg.segments_, rec5)
    out["trial_5000_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    rec = SoccerSession(progress=False).load()
    _, _, seg, _, _ = _segment(_config("robot"), rec)
    _score(seg.segments_, rec)
    out["default_session_s"] = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        long = FileSource(str(cmu / "4ch" / "86_02.csv"), rate_hz=120.0, labels=str(cmu / "4ch" /
                                                                                      "86_02.labels.csv")).load()
    n = long.n_samples // 4
    times = {}
    for k in (1, 4):
        part = long.slice(0, k * n)
        t0 = time.perf_counter()
        _segment(_config("mocap"), part)
        times[k] = time.perf_counter() - t0
    out["T_frames"], out["T_s"], out["4T_s"] = n, times[1], times[4]
    out["ratio_4T_T"] = times[4] / times[1]
    return out


# ---------------------------------------------------------------------------------------------- report
def _mean(rows: list[dict], method: str, key: str) -> float | None:
    v = [r["methods"][method][key] for r in rows if key in r["methods"].get(method, {})]
    return float(np.mean(v)) if v else None


def _scored(rows: list[dict], method: str) -> int:
    return sum(1 for r in rows if "F1" in r["methods"].get(method, {}))


def _print_group(title: str, rows: list[dict], methods: list[str]) -> None:
    from tabulate import tabulate

    others = [m for m in methods if m != "default"]
    table = []
    for r in rows:
        d = r["methods"]["default"]
        mg = r["margins"]
        table.append([r["name"], r["channels"], d["P"], d["R"], d["F1"], d["frame_accuracy"], d["ari"],
                      f"{d['types_captured']}/{d['n_types']}", f"{d['n_cuts']}/{d['n_true_cuts']}",
                      {True: "yes", False: "NO", None: "-"}[d["repeats_merged"]],
                      mg["max_same"], mg["min_different"], r["estimates"]["period_s"], d["seconds"]]
                     + [r["methods"].get(m, {}).get("F1") for m in others])
    print(f"\n== {title}: the default config on each recording (F1 of the others: "
          + ", ".join(f"{SHORT[m]} = {m}" for m in others if m in SHORT) + ")")
    print(tabulate(table, floatfmt=".2f", headers=[
        "recording", "channels", "P", "R", "F1", "frame acc", "ARI", "types", "cuts", "repeats", "D same max",
        "D diff min", "period s", "s"] + [f"F1 {SHORT.get(m, m)}" for m in others]))
    print("  P, R, F1: cut precision, recall and F1 within 0.5 s (a cut inside an annotated window counts); "
          "frame acc, ARI: of the frames' actions against their labels; types: behaviours with an action of "
          "their own / labelled behaviours; cuts: found / labelled; repeats: a behaviour met twice is one "
          "action; D same max, D diff min: the largest same-behaviour and smallest different-behaviour "
          "distance between segments (merging joins below log10(merge_ratio)); period s: the estimated cycle "
          "period; s: the segmentation's seconds; F1 <method>: each other method's F1")
    keys = ("P", "R", "F1", "frame_accuracy", "ari")
    means = [[m, ON[m], *[_mean(rows, m, k) for k in keys], f"{_scored(rows, m)}/{len(rows)}"]
             for m in methods]
    print(f"-- {title}: mean over the group")
    print(tabulate(means, headers=["method", "on", "P", "R", "F1", "frame acc", "ARI", "scored"],
                   floatfmt=".3f"))


def _real_checks(group: str, rows: list[dict]) -> list[tuple[str, bool]]:
    checks = []
    p, r_, acc, ari = (_mean(rows, "default", k) for k in ("P", "R", "frame_accuracy", "ari"))
    checks.append((f"{group}: mean P {p:.3f} >= 0.90", p >= 0.9))
    checks.append((f"{group}: mean R {r_:.3f} >= 0.90 (inside the annotated window counts)", r_ >= 0.9))
    checks.append((f"{group}: mean frame accuracy {acc:.3f} >= 0.85", acc >= 0.85))
    if group == G4:
        checks.append((f"{group}: mean ARI {ari:.3f} >= 0.85 (AutoPlait's published 0.81, over 9 trials of "
                       "this protocol)", ari >= 0.85))
    worst = min((x["methods"]["default"][k], x["name"]) for x in rows for k in ("P", "R", "frame_accuracy"))
    checks.append((f"{group}: no recording below 0.75 on P, R or frame accuracy (worst {worst[0]:.2f}, "
                   f"{worst[1]})", worst[0] >= 0.75))
    uncut = [x["name"] for x in rows if x["methods"]["default"]["n_cuts"] == 0
             and x["methods"]["default"]["n_true_cuts"] > 0]
    checks.append((f"{group}: every recording of several behaviours cut at least once"
                   + (f" (no cut: {', '.join(uncut)})" if uncut else ""), not uncut))
    return checks


def _f1_check(group: str, rows: list[dict], methods: list[str]) -> tuple[str, bool]:
    f1 = _mean(rows, "default", "F1")
    peers = {m: _mean(rows, m, "F1") for m in methods if m not in ("default", "default_before")}
    scored = [(v, m) for m, v in peers.items() if v is not None]
    if not scored:
        return (f"{group}: mean F1 {f1:.3f}, no peer scored", True)
    best = max(scored)
    return (f"{group}: mean F1 {f1:.3f} ahead of every peer (best: {best[1]} on the {ON[best[1]]} "
            f"{best[0]:.3f})", f1 > best[0])


def _sim_checks(sim: list[dict]) -> list[tuple[str, bool]]:
    checks = []
    for noise, lo in ((0.0, 0.95), (0.003, 0.95), (0.01, 0.90)):
        rows = [r for r in sim if abs(float(r["name"].split()[-1]) - noise) < 1e-12]
        if rows:
            d = [r["methods"]["default"] for r in rows]
            ok = all(x["precision"] >= lo and x["recall"] >= lo for x in d)
            ok_types = all(x["types_captured"] == x["n_types"] and x["repeats_merged"] is not False
                           for x in d)
            checks.append((f"{GSIM}, noise {noise:g}: every session P and R >= {lo} (worst P "
                           f"{min(x['precision'] for x in d):.2f}, R {min(x['recall'] for x in d):.2f})", ok))
            if noise < 0.01:
                checks.append((f"{GSIM}, noise {noise:g}: every session 6 of 6 types and repeats merged",
                               ok_types))
    default = [r for r in sim if r["name"] == "sim A 0.6s 0"]
    if default:
        d = default[0]["methods"]["default"]
        checks.append((f"{GSIM}, the default session: P {d['precision']:.2f}, R {d['recall']:.2f}, types "
                       f"{d['types_captured']} of {d['n_types']}", d["precision"] == d["recall"] == 1.0
                       and d["types_captured"] == d["n_types"]))
    return checks


def report(results: list[dict], spd: dict | None, out: Path) -> list[tuple[str, bool]]:
    """Print the tables per group and the targets; write ``recognition.json``, ``.csv`` and ``.png``."""
    from tabulate import tabulate

    methods = [m for m in METHODS if any(m in r["methods"] for r in results)]
    groups = {g: [r for r in results if r["group"] == g] for g in GROUPS}
    groups = {g: rows for g, rows in groups.items() if rows}
    for g, rows in groups.items():
        _print_group(g, rows, methods)
    real = [r for r in results if r["kind"] == "mocap"]
    if len([g for g in groups if g != GSIM]) > 1:
        keys = ("P", "R", "F1", "frame_accuracy", "ari")
        means = [[m, ON[m], *[_mean(real, m, k) for k in keys]] for m in methods]
        print(f"\n== all {len(real)} real recordings: mean over the recordings")
        print(tabulate(means, headers=["method", "on", "P", "R", "F1", "frame acc", "ARI"], floatfmt=".3f"))
    checks: list[tuple[str, bool]] = []
    for g, rows in groups.items():
        checks += _sim_checks(rows) if g == GSIM else _real_checks(g, rows)
        checks.append(_f1_check(g, rows, methods))
    if spd:
        checks.append((f"speed: a 5,000-frame 120 Hz trial in {spd['trial_5000_s']:.1f} s <= 30 s",
                       spd["trial_5000_s"] <= 30))
        checks.append((f"speed: the default session in {spd['default_session_s']:.1f} s <= 40 s",
                       spd["default_session_s"] <= 40))
        checks.append((f"speed: time(4T) / time(T) = {spd['ratio_4T_T']:.2f} <= 4.5 (T = {spd['T_frames']} "
                       f"frames: {spd['T_s']:.1f} s against {spd['4T_s']:.1f} s)", spd["ratio_4T_T"] <= 4.5))
    print("\n== targets")
    for text, ok in checks:
        print(f"  {'PASS' if ok else 'MISS'}  {text}")
    out.mkdir(parents=True, exist_ok=True)
    from importlib.metadata import version

    from hoapexp.io import versions

    summary = {"results": results, "speed": spd, "versions": {**versions(), "hmmlearn": version("hmmlearn")},
               "targets": checks}
    (out / "recognition.json").write_text(json.dumps(summary, indent=1, default=float))
    lines = ["recording,method,P,R,F1,frame_accuracy,ari,types,n_cuts,n_true_cuts,group,on"]
    for r in results:
        for m, v in r["methods"].items():
            if "F1" in v:
                lines.append(f"{r['name']},{m},{v['P']:.4f},{v['R']:.4f},{v['F1']:.4f},{v['frame_accuracy']:.4f},"
                             f"{v['ari']:.4f},{v['types_captured']}/{v['n_types']},{v['n_cuts']},{v['n_true_cuts']},"
                             f"{r['group']},{ON[m]}")
    (out / "recognition.csv").write_text("\n".join(lines) + "\n")
    _figure(results, methods, groups, out / "recognition.png")
    print(f"\nwritten: {out}/recognition.json, recognition.csv, recognition.png")
    return checks


def _figure(results: list[dict], methods: list[str], groups: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["name"] for r in results]
    F = np.array([[r["methods"].get(m, {}).get("F1", np.nan) for m in methods] for r in results])
    fig, axes = plt.subplots(1, 2, figsize=(16, max(4.0, 0.28 * len(names) + 1.5)),
                             gridspec_kw={"width_ratios": [3, 1.4]})
    im = axes[0].imshow(F, aspect="auto", cmap="viridis", vmin=0, vmax=1)
    axes[0].set_xticks(range(len(methods)), methods, rotation=30, ha="right", fontsize=8)
    axes[0].set_yticks(range(len(names)), names, fontsize=7)
    for i in range(F.shape[0]):
        for j in range(F.shape[1]):
            if np.isfinite(F[i, j]):
                axes[0].text(j, i, f"{F[i, j]:.2f}", ha="center", va="center", fontsize=6,
                             color="w" if F[i, j] < 0.6 else "k")
    fig.colorbar(im, ax=axes[0], label="cut F1 (0.5 s, annotated windows count)")
    axes[0].set_title("cut F1 per recording and method")
    w = 0.8 / max(1, len(groups))
    for k, (g, rows) in enumerate(groups.items()):
        m = [_mean(rows, x, "F1") or 0.0 for x in methods]
        axes[1].barh(np.arange(len(methods)) + w * k - 0.4 + w / 2, m, w, label=g)
    axes[1].set_yticks(range(len(methods)), methods, fontsize=8)
    axes[1].invert_yaxis()
    axes[1].set_xlim(0, 1)
    axes[1].set_xlabel("mean cut F1 over the group")
    axes[1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _worker(args):
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    case, claspy_python = args
    return run_case(case, None if case.get("crop") else claspy_python)  # ClaSP: the whole recordings only


# ---------------------------------------------------------------------------------------------- --compare
def compare_case(case: dict) -> list[dict]:
    """The default config and each of :data:`ALTERNATIVES` on one recording (the same latent for all):
    [{"name", "group", "variant", scores}]."""
    import torch
    from omegaconf import OmegaConf

    from hoapexp.tasks.segment import make_component

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    torch.set_num_threads(1)
    rec = _load(case)
    cfg = _config(case["kind"])
    _, Z, seg, runtime, _ = _segment(cfg, rec)
    rows = [{"name": case["name"], "group": case["group"], "variant": "default",
             **_score(seg.segments_, rec)}]
    for alt in ALTERNATIVES:
        node = OmegaConf.merge(cfg.segmenter, alt)
        s = make_component("segmenter", node, **runtime).fit(Z)
        rows.append({"name": case["name"], "group": case["group"],
                     "variant": ", ".join(f"{k}={v}" for k, v in alt.items()), **_score(s.segments_, rec)})
    return rows


def compare(cases: list[dict], jobs: int) -> None:
    """Print, per group, each alternative's mean P, R, F1, frame accuracy, ARI and worst F1."""
    from tabulate import tabulate
    from tqdm.auto import tqdm

    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        rows = [r for f in tqdm([pool.submit(compare_case, c) for c in cases], desc="recordings", unit="rec")
                for r in f.result()]
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    for g in GROUPS:
        gr = [r for r in rows if r["group"] == g]
        if not gr:
            continue
        table = []
        for v in variants:
            vr = [r for r in gr if r["variant"] == v]
            table.append([v, *[float(np.mean([r[k] for r in vr])) for k in ("P", "R", "F1", "frame_accuracy",
                                                                             "ari")],
                          min(r["F1"] for r in vr)])
        print(f"\n== {g} ({len(gr) // len(variants)} recordings): the curve segmenter's alternatives")
        print(tabulate(table, headers=["segmenter", "P", "R", "F1", "frame acc", "ARI", "worst F1"],
                       floatfmt=".3f"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", default=str(REPO.parent / "shared"), help="the shared folder (data/ inside)")
    ap.add_argument("--sim", choices=("full", "small", "none"), default="full")
    ap.add_argument("--jobs", type=int, default=2, help="recordings segmented at once (one core each)")
    ap.add_argument("--claspy-python", default=None, help="a Python with claspy 0.2.8 (runs ClaSP)")
    ap.add_argument("--out", default=str(REPO / "outputs" / "bench_recognition" /
                                         time.strftime("%Y-%m-%d_%H-%M-%S")))
    ap.add_argument("--no-speed", action="store_true")
    ap.add_argument("--no-crops", action="store_true", help="leave the sub-recordings out")
    ap.add_argument("--compare", action="store_true",
                    help="only the curve segmenter's alternatives against its default, per group")
    args = ap.parse_args(argv)
    shared = Path(args.shared)
    real = real_cases(shared)
    cases = real + ([] if args.no_crops else crop_cases(real)) + sim_cases(args.sim)
    if not cases:
        print(f"error: no labelled recordings under {shared}/data and --sim none", file=sys.stderr)
        return 2
    if args.compare:
        compare(cases, args.jobs)
        return 0
    if not args.claspy_python:
        print("ClaSP: not run (give --claspy-python PATH, a Python with claspy 0.2.8)")
    from tqdm.auto import tqdm

    results = []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(_worker, (c, args.claspy_python)) for c in cases]
        for f in tqdm(futures, desc="recordings", unit="rec"):
            results.append(f.result())
    spd = None if args.no_speed or not (shared / "data" / "cmu" / "86_01.amc").exists() else speed(shared)
    checks = report(results, spd, Path(args.out))
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
