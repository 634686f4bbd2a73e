"""Targets of the walk optimisation, printed from a walk_opt run folder (or a fresh run).

    python benchmarks/bench_walk_opt.py --run DIR         # DIR from python -m hoapexp +experiment=walk_opt
    python benchmarks/bench_walk_opt.py                   # runs walk_opt first (about 10 minutes)
    python benchmarks/bench_walk_opt.py --bands DIR       # each axis's gyro RMS by frequency band

Targets at 1x: optimised / baseline gyro RMS <= 0.71 on the vertical axis and < 1 on the other two,
distance >= baseline's, no fall, lower angular-momentum RMS; per-step solve median <= 1 ms (phase) and <= 5
ms (latent3d), matching the dense grid; Pinocchio against MuJoCo angular momentum below 1e-6 relative.
At the faster gaits, each optimiser's walk by its speed over the 1x replay's (along the replay's direction
of travel, up to any fall): at 3x >= 2x, at a smaller factor k >= 0.8 k, up and straight (heading within 15
degrees over the window); faster than every plain replay of the run and the stabilised replay at that
factor that stay up; at 2x and 3x each gyro axis at or below the stabilised replay's; the latent
optimiser's solve median <= 5 ms. With --conditions: the same over a conditions' study (at 3x on the
default walk and 6 of 8 learning seeds), and its time (90 minutes on 2 cores).

Which axis: paper 2 reports its "Y-axis gyroscope (vertical direction)" (0.3221 against 0.4509) and reads a
lower value as "walk straighter forward with less unexpected turn": its simulator's Y is up, so the
axis is the yaw rate. Our IMU frame is the torso's, z up, so the 0.71 target is checked on gyro z.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from hoapexp.regen.study.metrics import travel_m


def _mark(ok: bool) -> str:
    return "ok  " if ok else "MISS"


def report(m: dict) -> str:
    lines = []
    b = m["baseline"]
    gb = b["gyro_rms"]
    lines.append(
        f"action {m['action']['id']} ({m['action']['label']}), phase rate "
        f"{m['action']['phase_rate_rad_s']:.3f} rad/s"
    )
    lines.append(
        f"baseline: gyro RMS x {gb[0]:.4f} y {gb[1]:.4f} z {gb[2]:.4f}; distance {b['distance_m']:.3f} m; "
        f"fell {b['fell']}; L rms {b['angmom_rms']:.4f}; heading {b['heading_drift_deg']:.1f} deg"
    )
    for kind, v in m["optimisers"].items():
        f = v["final"]
        g, r = f["gyro_rms"], f["gyro_rms_ratio"]
        lines.append(
            f"{kind} (eps {v['eps_theta']:.4f}, iteration {f['iteration']}): gyro RMS x {g[0]:.4f} "
            f"y {g[1]:.4f} z {g[2]:.4f}; ratio x {r[0]:.3f} y {r[1]:.3f} z {r[2]:.3f}"
        )
        t = targets_1x(f, b)
        lines.append(
            f"  {_mark(t['z<=0.71'])} Z (vertical) ratio <= 0.71 (by {r[2] - 0.71:+.3f})   "
            f"{_mark(t['x lower'])} X lower   {_mark(t['y lower'])} Y lower"
        )
        lines.append(
            f"  {_mark(t['distance'])} distance {travel_m(f, b):.3f} m along the baseline's travel "
            f"(baseline {travel_m(b, b):.3f})   {_mark(t['no fall'])} fell {f['fell']}   "
            f"{_mark(t['L lower'])} L rms {f['angmom_rms']:.4f} "
            f"(ratio {f['angmom_rms_ratio']:.3f})   heading {f['heading_drift_deg']:.1f} deg"
        )
        limit = 1.0 if kind == "phase" else 5.0
        dc = f.get("dense_check", {})
        lines.append(
            f"  {_mark(f['solve_ms_median'] <= limit)} solve median {f['solve_ms_median']:.3f} ms, "
            f"p95 {f['solve_ms_p95']:.3f} ms (target median <= {limit:g} ms); NLP fallbacks "
            f"{f['nlp_fallbacks']} of {f['nlp_steps']}; dense grid ({dc.get('n_checked', 0)} steps) "
            f"{dc.get('dense_ms_median', float('nan')):.2f} ms, answer matched on "
            f"{100 * dc.get('matches_dense', float('nan')):.0f}% (worst rel gap "
            f"{dc.get('worst_rel_gap', float('nan')):+.2e})"
        )
        hist = [[round(x, 3) for x in it["gyro_rms_ratio"]] for it in v["iterations"]]
        held = [[round(x, 3) for x in it["model_held_out_rms"]] for it in v["iterations"]]
        lines.append(f"  per iteration: gyro ratios (x, y, z) {hist}; F held-out one-step RMS {held}")
    rate1 = b.get("phase_rate_rad_s")
    lines += peer_lines(m)
    lines += speed_lines(m)
    for k, e in m.get("speedups", {}).items():
        parts = []
        walks = {}
        for name, f in e.items():
            walks[name] = walked = (not f["fell"]) and f["distance_m"] > 0.02
            # how fast the phase really advanced, against the 1x replay's rate (an optimiser may slow it)
            rate = f.get("phase_rate_rad_s")
            pace = f", phase rate {rate / rate1:.2f}x the 1x rate" if rate and rate1 else ""
            verdict = "walks" if walked else "fails"
            solve = f", solve median {f['solve_ms_median']:.2f} ms" if f.get("solve_ms_median") else ""
            parts.append(f"{name}: {verdict} (dist {f['distance_m']:.3f} m, fell {f['fell']}{pace}{solve})")
        lines.append(f"speed {k}: " + "; ".join(parts))
        if k == "x3" and not walks.get("baseline", True):
            for name in (n for n in walks if n in OPTIMISERS):
                lines.append(f"  {_mark(walks[name])} x3: {name} keeps walking where the baseline fails")
    lines.append(f"made with {_versions_line(m)}")
    d = m["dynamics_check"]
    lines.append(
        f"{_mark(d['angmom_max_rel_diff'] < 1e-6)} Pinocchio vs MuJoCo angular momentum: max rel "
        f"{d['angmom_max_rel_diff']:.2e}, max abs {d['angmom_max_abs_diff']:.2e} kg m^2/s "
        f"({d['n_runs']} runs)"
    )
    return "\n".join(lines)


OPTIMISERS = ("phase", "latent3d")
#: the latent optimiser's parts at a faster gait (its new cycle's walk, its step-by-step NLP around it)
PARTS = ("cycle", "latent3d_steps")
MAX_HEADING_DEG = 15.0


def _speed_need(k: float) -> float:
    """The speed a gait at factor ``k`` must reach, over the 1x replay's: 2 at factor 3, else 0.8 k."""
    return 2.0 if k >= 3 else 0.8 * k


def _speed(f: dict, m: dict) -> float:
    """A faster gait's walk ``f``: its speed over the 1x replay's, along the 1x replay's direction of travel
    (the study's ``speed_ratio``; its forward speeds' ratio in a folder without one)."""
    return f["speed_ratio"] if "speed_ratio" in f else f["speed_m_s"] / m["baseline"]["speed_m_s"]


def _walks(f: dict) -> bool:
    """Stays up and keeps its heading within 15 degrees over the window."""
    return (not f["fell"]) and abs(f.get("heading_drift_deg", 0.0)) <= MAX_HEADING_DEG


def _fastest_plain(m: dict) -> tuple[float, str]:
    """(speed over the 1x replay's, speed key) of the fastest plain replay of the run that stays up."""
    plain = [(1.0, "x1")] + [(_speed(e["baseline"], m), key)
                             for key, e in m.get("speedups", {}).items() if not e["baseline"]["fell"]]
    return max(plain)


def speed_targets(m: dict) -> dict[str, dict[str, dict[str, bool]]]:
    """The faster gaits' targets, judged by walking speed (m/s along the 1x replay's direction of travel up
    to any fall) against the 1x replay's, by speed key and optimiser: ``speed`` at factor 3 at least 2x it,
    at a smaller factor k at least 0.8 k, up and straight (heading within 15 degrees); ``peers`` faster than
    the fastest plain replay of the run that stays up and than the stabilised replay at that factor where it
    stays up; ``gyro`` (factors 2 and above) each axis's gyro RMS at or below the stabilised replay's there;
    ``solve`` the latent optimiser's per-step median <= 5 ms (where it solves NLPs at that factor)."""
    fastest = _fastest_plain(m)[0]
    out = {}
    for key, e in m.get("speedups", {}).items():
        k = float(key[1:])
        st = e.get("stabilised")
        peers = [fastest] + ([_speed(st, m)] if st and not st["fell"] else [])
        out[key] = {}
        for name in (n for n in OPTIMISERS if n in e):
            f = e[name]
            t = {"speed": _walks(f) and _speed(f, m) >= _speed_need(k),
                 "peers": _walks(f) and all(_speed(f, m) > p for p in peers)}
            if st and k >= 2:
                t["gyro"] = bool(np.all(np.asarray(f["gyro_rms"]) <= np.asarray(st["gyro_rms"])))
            solve = (e.get(f"{name}_steps") or f).get("solve_ms_median")
            if name == "latent3d" and solve is not None:
                t["solve"] = solve <= 5.0
            out[key][name] = t
    return out


def under_stabilised(f: dict, st: dict) -> bool:
    """Whether walk ``f`` stays up with each gyro axis's ratio at or below the stabilised replay ``st``'s."""
    return bool(np.all(np.asarray(f["gyro_rms_ratio"]) <= np.asarray(st["gyro_rms_ratio"]))) and not f["fell"]


def peer_lines(m: dict) -> list[str]:
    """The stabilised replay at 1x (the peer), and whether each optimiser's final walk is at or below its
    ratio on every axis, up; nothing where the run has no stabiliser."""
    st = m.get("stabilised")
    if not st:
        return []
    ref = np.asarray(st["gyro_rms_ratio"])
    under = " (the optimisers learn on top of it)" if st.get("under_optimisers") else ""
    lines = [f"stabilised replay{under}: ratio x {ref[0]:.3f} y {ref[1]:.3f} z {ref[2]:.3f}; distance "
             f"{st['distance_m']:.3f} m; fell {st['fell']}"]
    for kind, v in m["optimisers"].items():
        f = v["final"]
        ok = under_stabilised(f, st)
        lines.append(f"  {_mark(ok)} {kind} at or below the stabilised replay on every axis")
    return lines


def speed_lines(m: dict) -> list[str]:
    """One line per faster gait: each walk's speed as a ratio to the 1x replay's (and to the pattern
    generator's ceiling), and the targets."""
    v1 = m["baseline"]["speed_m_s"]
    if not m.get("speedups") or not v1 > 0:
        return []
    targets = speed_targets(m)
    best, at = _fastest_plain(m)
    lines = [f"walking speed: the 1x replay {v1:.4f} m/s; the fastest plain replay that stays up {best:.2f}x "
             f"(at {at})"]
    c = (m.get("ceiling") or {}).get("rate_limited")
    if c:
        w = (m.get("ceiling") or {}).get("within_limit")
        within = f"{w['speed_m_s']:.4f} m/s = {w['speed_m_s'] / v1:.2f}x" if w else "none"
        lines.append(f"the pattern generator's ceiling: {c['speed_m_s']:.4f} m/s = "
                     f"{c['speed_m_s'] / v1:.2f}x (its fastest straight walk, rate-limited to the joint "
                     "speed; planned within the "
                     f"limit: {within})")
    for key, e in m["speedups"].items():
        need = _speed_need(float(key[1:]))
        parts = []
        for name, f in e.items():
            ceil = f" = {f['ceiling_ratio']:.2f} of the ceiling" if f.get("ceiling_ratio") is not None else ""
            turn = f", heading {f['heading_drift_deg']:+.0f} deg" if "heading_drift_deg" in f else ""
            parts.append(f"{name} {_speed(f, m):.2f}x{ceil}{turn}{' (fell)' if f['fell'] else ''}")
        lines.append(f"  {key}: " + "; ".join(parts))
        src = e.get("latent3d", {}).get("from")
        if src:
            lines.append(f"    latent3d's walk: {src}")
        for name, t in targets[key].items():
            marks = [f"{_mark(t['speed'])} >= {need:.2f}x, up, straight",
                     f"{_mark(t['peers'])} faster than every plain replay and the stabilised one"]
            if "gyro" in t:
                marks.append(f"{_mark(t['gyro'])} gyro at or below the stabilised replay's")
            if "solve" in t:
                marks.append(f"{_mark(t['solve'])} solve median <= 5 ms")
            lines.append(f"    {name}: " + "   ".join(marks))
    return lines


def targets_1x(f: dict, b: dict) -> dict[str, bool]:
    """The five 1x targets of an optimiser's final iteration ``f`` against the baseline ``b``."""
    r = [f["gyro_rms"][i] / b["gyro_rms"][i] for i in range(3)]
    return {
        "z<=0.71": r[2] <= 0.71,
        "x lower": r[0] < 1,
        "y lower": r[1] < 1,
        "distance": travel_m(f, b) >= travel_m(b, b),
        "no fall": not f["fell"],
        "L lower": f["angmom_rms"] < b["angmom_rms"],
    }


def runs_table(named: list[tuple[str, dict]]) -> str:
    """One row per run folder and optimiser (several seeds, say): the 1x ratios, which targets hold, and
    each optimiser's mean ratios over the runs, then for each target on how many runs it holds, and a note
    when the runs replay different walks (another seed, step period or order; regen.seed varies the learning
    only)."""
    from tabulate import tabulate

    rows, means, held = [], {}, {}
    for name, m in named:
        b = m["baseline"]
        for kind, v in m["optimisers"].items():
            f = v["final"]
            r = [f["gyro_rms"][i] / b["gyro_rms"][i] for i in range(3)]
            dist, L = travel_m(f, b) / travel_m(b, b), f["angmom_rms"] / b["angmom_rms"]
            t = targets_1x(f, b)
            missed = [k for k, ok in t.items() if not ok]
            rows.append([name, kind, *r, dist, L, f"{sum(t.values())}/{len(t)}", ", ".join(missed) or "-"])
            means.setdefault(kind, []).append([*r, dist, L])
            held.setdefault(kind, []).append(t)
    for kind, vals in means.items():
        mean = np.mean(np.asarray(vals, float), axis=0)
        rows.append([f"mean of {len(vals)}", kind, *mean.tolist(), "", ""])
    header = ["run", "optimiser", "x ratio", "y ratio", "z ratio", "distance ratio", "L ratio", "targets",
              "missed"]
    lines = [tabulate(rows, headers=header, floatfmt=".4f"), "",
             "each target, on how many of the runs it holds:"]
    for kind, ts in held.items():
        lines.append(f"  {kind}: " + ", ".join(f"{k} {sum(t[k] for t in ts)}/{len(ts)}" for k in ts[0]))
    walks = _group(replays(named))
    if len(walks) > 1:
        lines += ["", f"note: these runs replay {len(walks)} different walks (their baselines differ), "
                  "so each ratio is against its own replay (regen.seed varies the learning on one walk, seed "
                  "the walk too):"]
        lines += [f"  walk {i + 1}: " + ", ".join(g) for i, g in enumerate(walks.values())]
    made = _group({name: _versions_line(m) for name, m in named})
    if len(made) > 1:
        lines += ["", "note: these runs were made with different package versions (a MuJoCo upgrade alone "
                  "moves every walk), so their figures do not compare:"]
        lines += [f"  {v}: " + ", ".join(g) for v, g in made.items()]
    return "\n".join(lines)


def conditions_table(named: list[tuple[str, dict]], wall_s: float | None = None) -> str:
    """The targets over a conditions' study (``+experiment=walk_conditions``, one run per condition): each
    optimiser's 1x targets held on what share of the runs (phase >= 90%, latent3d >= 75%) and its mean ratio
    per axis (<= 0.80); ahead of the stabilised replay (the best optimised walk at or below its ratio on
    every axis, on >= 75% of the runs); at 3x the latent optimiser's speed (>= 2x, up, on >= 75%)."""
    lines = [runs_table(named), ""]
    need = {"phase": 0.90, "latent3d": 0.75}
    for kind in need:
        runs = [(n, m) for n, m in named if kind in m.get("optimisers", {})]
        if not runs:
            continue
        ok = [all(targets_1x(m["optimisers"][kind]["final"], m["baseline"]).values()) for _, m in runs]
        mean = np.mean([m["optimisers"][kind]["final"]["gyro_rms_ratio"] for _, m in runs], axis=0)
        share = sum(ok) / len(ok)
        lines.append(f"{_mark(share >= need[kind])} {kind}: every 1x target on {sum(ok)} of {len(ok)} runs "
                     f"(target {need[kind]:.0%})   {_mark(bool(np.all(mean <= 0.80)))} mean ratios "
                     f"{' / '.join(f'{v:.3f}' for v in mean)} (target <= 0.80 each)")
    peer = [(n, m) for n, m in named if "stabilised" in m]
    if peer:
        ahead = []
        for _, m in peer:
            ahead.append(any(under_stabilised(v["final"], m["stabilised"]) for v in m["optimisers"].values()))
        share = sum(ahead) / len(ahead)
        lines.append(f"{_mark(share >= 0.75)} ahead of the stabilised replay on every axis on {sum(ahead)} "
                     f"of {len(ahead)} runs (target 75%)")
    speeds = speeds_table(named)
    lines += (["", speeds, ""] if speeds else []) + fast_lines(named)
    cpu = [m.get("cpu_seconds") for _, m in named]
    if wall_s is not None or all(c is not None for c in cpu):
        parts = [] if wall_s is None else [f"{wall_s / 60:.0f} min from its first job's start to its last "
                                           "job's end"]
        if all(c is not None for c in cpu):
            parts.append(f"its jobs' CPU time over 2 cores {sum(cpu) / 2 / 60:.0f} min (what 2 free cores "
                         "take, two jobs at a time)")
        took = sum(cpu) / 2 if all(c is not None for c in cpu) else wall_s
        lines.append(f"{_mark(took <= 90 * 60)} the study: " + "; ".join(parts) + " (target 90 min on 2 "
                     "cores)")
    return "\n".join(lines)


def _cell(f: dict | None, m: dict) -> str:
    """A faster walk's speed over the 1x replay's, marked where it fell (F) or turned beyond 15 degrees
    (T)."""
    if not f:
        return "-"
    mark = "F" if f["fell"] else ("T" if abs(f.get("heading_drift_deg", 0.0)) > MAX_HEADING_DEG else "")
    return f"{_speed(f, m):.2f}{mark}"


def speeds_table(named: list[tuple[str, dict]]) -> str:
    """Per run and factor: the latent optimiser's walk, the new cycle's, the phase optimiser's, the plain
    and the stabilised replay's, each as speed over the 1x replay's (F: fell, T: turned beyond 15 degrees;
    a speed is taken up to a fall)."""
    keys = sorted({k for _, m in named for k in m.get("speedups", {})}, key=lambda k: float(k[1:]))
    if not keys:
        return ""
    rows = []
    for name, m in named:
        for key in keys:
            e = m.get("speedups", {}).get(key)
            if e:
                rows.append([name, key, *(_cell(e.get(w), m) for w in
                                          ("latent3d", "cycle", "phase", "baseline", "stabilised"))])
    header = ["run", "factor", "latent3d", "its cycle", "phase", "plain replay", "stabilised replay"]
    note = ("speed over the 1x replay's, along its direction of travel (F: fell, the speed up to the fall; "
            "T: turned beyond 15 degrees)")
    from tabulate import tabulate

    return note + "\n" + tabulate(rows, headers=header, disable_numparse=True)


def fast_lines(named: list[tuple[str, dict]]) -> list[str]:
    """The faster gaits' targets over a conditions' study: at 3x the latent optimiser at >= 2x the 1x speed,
    up and straight, on the default walk and on >= 6 of the 8 learning seeds; at 2x >= 1.6x; at every
    factor faster than the plain and stabilised replays; at 2x and 3x its gyro at or below the stabilised
    replay's; its solve median <= 5 ms at every factor."""
    lines: list[str] = []
    per = {name: speed_targets(m) for name, m in named}
    seeds = [n for n in per if n.startswith("seed")]
    default = next((n for n in per if n in ("seed0", "default")), None)
    for key, need in (("x3", 2.0), ("x2", 1.6)):
        ok = {n: t.get(key, {}).get("latent3d", {}).get("speed") for n, t in per.items()}
        ok = {n: v for n, v in ok.items() if v is not None}
        if not ok:
            continue
        on_seeds = sum(bool(ok.get(n)) for n in seeds)
        passed = bool(ok.get(default)) and on_seeds >= min(6, len(seeds))
        lines.append(f"{_mark(passed)} {key}: latent3d >= {need:.1f}x, up and straight: "
                     f"{'on' if ok.get(default) else 'not on'} the default walk, on {on_seeds} of "
                     f"{len(seeds)} learning seeds (target: the default and 6 of 8), on "
                     f"{sum(ok.values())} of {len(ok)} conditions")
    for what, label in (("peers", "faster than every plain replay and the stabilised one"),
                        ("gyro", "gyro at or below the stabilised replay's (2x, 3x)"),
                        ("solve", "solve median <= 5 ms")):
        vals = [t[what] for targets in per.values() for key, e in targets.items()
                for name, t in e.items() if name == "latent3d" and what in t]
        if vals:
            lines.append(f"{_mark(all(vals))} latent3d {label}: on {sum(vals)} of {len(vals)} (condition, "
                         "factor) pairs")
    return lines


def sweep_wall_s(sweep: Path) -> float | None:
    """Seconds from the first job's start (its config written) to the last job's end (its metrics.json)."""
    jobs = [d for d in sweep.iterdir() if (d / "metrics.json").is_file() and (d / ".hydra").is_dir()]
    if not jobs:
        return None
    starts = [(d / ".hydra" / "config.yaml").stat().st_mtime for d in jobs
              if (d / ".hydra" / "config.yaml").is_file()]
    if not starts:
        return None
    start = min(starts)
    return max((d / "metrics.json").stat().st_mtime for d in jobs) - start


def condition_runs(sweep: Path) -> list[tuple[str, dict]]:
    """(condition, metrics) of each finished job of a conditions' sweep folder (its +condition override)."""
    out = []
    for job in sorted((d for d in sweep.iterdir() if (d / "metrics.json").is_file()), key=lambda d: d.name):
        ov = job / ".hydra" / "overrides.yaml"
        text = ov.read_text() if ov.is_file() else ""
        name = next((ln.split("=", 1)[1].strip() for ln in text.splitlines() if "condition=" in ln), job.name)
        out.append((name, json.loads((job / "metrics.json").read_text())))
    return out


def _group(key_of: dict[str, object]) -> dict[object, list[str]]:
    """The run names of ``key_of`` (name -> key) grouped by key, in first-seen order."""
    groups: dict[object, list[str]] = {}
    for name, key in key_of.items():
        groups.setdefault(key, []).append(name)
    return groups


def _versions_line(m: dict) -> str:
    """The package versions a run folder's metrics.json records (runs made before it recorded them:
    "versions not recorded")."""
    v = m.get("versions")
    if not v:
        return "versions not recorded"
    return ", ".join(f"{k} {x}" for k, x in v.items() if k != "hoapexp" and x)


BAND_EDGES_HZ = (0.0, 1.2, 3.0, 8.0, 20.0)


def band_rms(x: np.ndarray, dt: float, edges=BAND_EDGES_HZ) -> np.ndarray:
    """The RMS of ``x`` (N,) (its mean included) split by frequency: (len(edges),) values, band i from
    edges[i] to edges[i+1] Hz, the last up to the Nyquist frequency. Their squares sum to mean(x**2)
    (Parseval, one-sided spectrum)."""
    n = len(x)
    power = np.abs(np.fft.rfft(np.asarray(x, float))) ** 2 / n**2
    power[1 : (n + 1) // 2] *= 2.0  # both sides, except the mean and (n even) the Nyquist bin
    f = np.fft.rfftfreq(n, dt)
    band = np.searchsorted(np.asarray(edges, float), f, side="right") - 1
    return np.sqrt(np.bincount(band, weights=power, minlength=len(edges)))


def _walk(path: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """(gyro (N, 3), phase (N,), dt) of a run's recording over its walking window (up to a fall), the
    samples walk_metrics' gyro RMS is taken over."""
    from types import SimpleNamespace

    from hoapexp.regen.study.metrics import walking_window

    z = np.load(path, allow_pickle=False)
    extras = {"walking": z["walking"], "fell": bool(z["fell"]), "fall_time": float(z["fall_time"])}
    idx = walking_window(SimpleNamespace(extras=extras, recording=SimpleNamespace(t=z["t"])))
    return z["gyro"][idx], z["theta"][idx], float(z["dt"])


def bands_table(run: Path, m: dict) -> str:
    """Each gyro axis's RMS by frequency band, the plain replay against each optimiser's final 1x
    iteration (runs/<kind>_iter<N>.npz), and the optimised phase step's fluctuation (its RMS about the
    action's own step, as a fraction of it) in the same bands: which frequencies an optimiser lowers or
    raises, and at which it moves its phase."""
    from tabulate import tabulate

    g0, _, dt = _walk(run / "runs" / "baseline.npz")
    rate = m["action"]["phase_rate_rad_s"]
    edges = list(BAND_EDGES_HZ) + [0.5 / dt]
    names = [f"{lo:g}-{hi:g} Hz" for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
    lines = [f"gyro RMS (rad/s) by frequency band; the gait cycle is {rate / (2 * np.pi):.2f} Hz, "
             f"the control step {dt * 1e3:g} ms"]
    for kind, v in m["optimisers"].items():
        it = v["final"]["iteration"]
        g1, th, _ = _walk(run / "runs" / f"{kind}_iter{it}.npz")
        rows = []
        for a, axis in enumerate("xyz"):
            b0, b1 = band_rms(g0[:, a], dt), band_rms(g1[:, a], dt)
            rows.append([f"{axis} replay", *b0, float(np.sqrt(np.mean(g0[:, a] ** 2)))])
            rows.append([f"{axis} {kind}", *b1, float(np.sqrt(np.mean(g1[:, a] ** 2)))])
            rows.append([f"{axis} ratio", *(b1 / b0), rows[-1][-1] / rows[-2][-1]])
        step = np.diff(np.unwrap(th)) / (rate * dt) - 1.0  # the phase step against the action's own
        rows.append(["phase step", *band_rms(step - step.mean(), dt), float(step.std())])
        lines += ["", f"{kind}, iteration {it}:",
                  tabulate(rows, headers=["", *names, "all"], floatfmt=".4f")]
    return "\n".join(lines)


def replays(named: list[tuple[str, dict]]) -> dict[str, tuple]:
    """Each run's baseline walk, as its rounded figures (gyro RMS, distance, L): runs whose replays
    differ (the run's seed refits the re-timed curve; regen.seed does not) get different keys."""
    out = {}
    for name, m in named:
        b = m["baseline"]
        out[name] = tuple(round(float(v), 9) for v in [*b["gyro_rms"], b["distance_m"], b["angmom_rms"]])
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=Path, default=None, help="a walk_opt run folder (with metrics.json)")
    ap.add_argument("--runs", type=Path, nargs="+", default=None,
                    help="several run folders (seeds, say): one table of their 1x targets and mean ratios")
    ap.add_argument("--conditions", type=Path, default=None,
                    help="a sweep folder of +experiment=walk_conditions: the targets over its conditions")
    ap.add_argument("--bands", type=Path, default=None,
                    help="a run folder: each axis's gyro RMS by frequency band, replay against optimised")
    ap.add_argument("overrides", nargs="*", help="config overrides for a fresh run")
    a = ap.parse_args(argv)
    if a.bands:
        f = a.bands / "metrics.json"
        if not f.is_file():
            sys.exit(f"error: {f} not found: --bands needs the folder of a finished walk_opt run")
        print(bands_table(a.bands, json.loads(f.read_text())))
        return 0
    if a.conditions:
        named = condition_runs(a.conditions)
        if not named:
            sys.exit(f"error: no finished job (metrics.json) under {a.conditions}")
        print(conditions_table(named, sweep_wall_s(a.conditions)))
        return 0
    if a.runs:
        named = []
        for d in a.runs:
            f = d / "metrics.json"
            if not f.is_file():
                sys.exit(f"error: {f} not found: each --runs folder must be a finished walk_opt run")
            named.append((str(d), json.loads(f.read_text())))
        print(runs_table(named))
        return 0
    if a.run is None:
        import torch

        from hoapexp.app import run
        from hoapexp.config_check import compose

        torch.set_num_threads(1)
        a.run = Path(tempfile.mkdtemp(prefix="bench_walk_opt_"))
        run(compose(["+experiment=walk_opt", "progress=false", *a.overrides]), a.run)
    f = a.run / "metrics.json"
    if not f.is_file():
        sys.exit(f"error: {f} not found: pass --run the folder of a finished +experiment=walk_opt run")
    m = json.loads(f.read_text())
    print(f"run folder: {a.run}")
    print(report(m))
    return 0


if __name__ == "__main__":
    sys.exit(main())
